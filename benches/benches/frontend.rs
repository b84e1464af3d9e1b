//! Localisation front end (beobot-vision `frontend`, `saliency`, `gabor`, `pyramid`):
//! the one-frame entry point at 160x120 on one core, its parts, and the parallel saliency at
//! 4000x4000 (dissertation Table 2.10), plus imageproc's Gaussian blur as a reference for the
//! pyramid step.

use std::hint::black_box;
use std::path::Path;

use beobot_vision::frontend::{FrontEnd, FrontEndParams, front_end, front_end_parallel};
use beobot_vision::gabor::{GaborParams, gabor_pyramid};
use beobot_vision::pyramid::{FloatImage, PyramidParams, gaussian_pyramid};
use beobot_vision::saliency::{
    SaliencyParams, SurroundResampling, saliency_maps, saliency_maps_parallel,
};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use image::RgbImage;

fn real_frame(w: u32, h: u32) -> RgbImage {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../testdata/saliency/stimuli/i05june05_static_street_boston_p1010764.jpg");
    let img = image::open(p).expect("fixture").to_rgb8();
    image::imageops::resize(&img, w, h, image::imageops::FilterType::Triangle)
}

fn bench_frontend(c: &mut Criterion) {
    let img = real_frame(160, 120);
    let mut g = c.benchmark_group("frontend_160x120");
    g.throughput(Throughput::Elements(160 * 120));
    let p = FrontEndParams::default();
    g.bench_function("front_end", |b| {
        b.iter(|| front_end(black_box(&img), &p).unwrap())
    });
    // The same frame through a `FrontEnd` that keeps its buffers from one frame to the next.
    let mut fe = FrontEnd::new(p.clone());
    g.bench_function("front_end_reused", |b| {
        b.iter(|| fe.run(black_box(&img)).unwrap())
    });
    g.bench_function("saliency_maps", |b| {
        b.iter(|| saliency_maps(black_box(&img), &p.saliency).unwrap())
    });
    // What each alternative costs: the Gabor bank with the local-max N(.) and weights split
    // among sub-channels (the earlier default), and the iterative N(.).
    let old = FrontEndParams {
        saliency: SaliencyParams::gabor_local_max(),
        ..FrontEndParams::default()
    };
    g.bench_function("front_end_gabor_local_max", |b| {
        b.iter(|| front_end(black_box(&img), &old).unwrap())
    });
    // The surround interpolated instead of repeated (the previous default).
    let bil = FrontEndParams {
        saliency: SaliencyParams {
            surround_resampling: SurroundResampling::Bilinear,
            ..SaliencyParams::default()
        },
        ..FrontEndParams::default()
    };
    g.bench_function("front_end_interpolated_surround", |b| {
        b.iter(|| front_end(black_box(&img), &bil).unwrap())
    });
    // BeobotBrainMT's center levels 1..3: no center-surround map at level 0.
    let mt = FrontEndParams {
        saliency: SaliencyParams::brain_mt_levels(),
        ..FrontEndParams::default()
    };
    g.bench_function("front_end_brain_mt_levels", |b| {
        b.iter(|| front_end(black_box(&img), &mt).unwrap())
    });
    let it = FrontEndParams {
        saliency: SaliencyParams::iterative(),
        ..FrontEndParams::default()
    };
    g.bench_function("front_end_iterative", |b| {
        b.iter(|| front_end(black_box(&img), &it).unwrap())
    });
    let gray = FloatImage::from_fn(160, 120, |x, y| {
        let q = img.get_pixel(x, y);
        image::Luma([(f32::from(q[0]) + f32::from(q[1]) + f32::from(q[2])) / 3.0])
    });
    g.bench_function("gaussian_pyramid_7", |b| {
        b.iter(|| gaussian_pyramid(black_box(&gray), &PyramidParams::beobot()).unwrap())
    });
    g.bench_function("oriented_pyramid_7x4", |b| {
        b.iter(|| {
            beobot_vision::oriented::oriented_pyramid_levels(
                black_box(&gray),
                7,
                4,
                &beobot_vision::oriented::OrientedParams::default(),
            )
            .unwrap()
        })
    });
    let map = FloatImage::from_fn(40, 30, |x, y| {
        image::Luma([((x * 7 + y * 13) % 17) as f32 + if (x, y) == (20, 15) { 40.0 } else { 0.0 }])
    });
    for (name, kind) in [
        (
            "normalize_iterative_40x30",
            beobot_vision::normalize::Normalization::Iterative { iterations: 1 },
        ),
        (
            "normalize_local_max_40x30",
            beobot_vision::normalize::Normalization::LocalMax,
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                beobot_vision::normalize::normalize(black_box(&map), kind, Some(10.0)).unwrap()
            })
        });
    }
    g.bench_function("gabor_pyramid_7x4", |b| {
        b.iter(|| {
            gabor_pyramid(
                black_box(&gray),
                &PyramidParams::beobot(),
                &GaborParams::default(),
            )
            .unwrap()
        })
    });
    g.bench_function("separable_filter_9tap_level0", |b| {
        b.iter(|| beobot_vision::pyramid::separable_filter(black_box(&gray), &[1.0; 9]).unwrap())
    });
    g.bench_function("gabor_magnitude_1_orientation_level0", |b| {
        b.iter(|| {
            beobot_vision::gabor::gabor_magnitude(black_box(&gray), 0.5, &GaborParams::default())
                .unwrap()
        })
    });
    g.bench_function("imageproc_gaussian_blur_f32_level0", |b| {
        b.iter(|| imageproc::filter::gaussian_blur_f32(black_box(&gray), 1.0))
    });
    g.finish();
}

fn bench_large(c: &mut Criterion) {
    let mut g = c.benchmark_group("saliency_large");
    g.sample_size(10);
    for &n in &[1000u32, 4000] {
        let img = real_frame(n, n);
        g.throughput(Throughput::Elements(u64::from(n) * u64::from(n)));
        let p = SaliencyParams::itti();
        g.bench_with_input(BenchmarkId::new("serial", n), &img, |b, img| {
            b.iter(|| saliency_maps(img, &p).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("parallel", n), &img, |b, img| {
            b.iter(|| saliency_maps_parallel(img, &p).unwrap())
        });
        let f = FrontEndParams {
            saliency: p.clone(),
            ..FrontEndParams::default()
        };
        g.bench_with_input(BenchmarkId::new("front_end_parallel", n), &img, |b, img| {
            b.iter(|| front_end_parallel(img, &f).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench_frontend, bench_large);
criterion_main!(benches);
