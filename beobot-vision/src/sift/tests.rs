use super::blur::Plane;
use super::descriptor::float_descriptor;
use super::*;
use image::Luma;
use proptest::prelude::*;

/// A dark Gaussian blob of standard deviation `s` px centerd at (cx, cy).
fn blob(w: u32, h: u32, cx: f32, cy: f32, s: f32) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        let d2 = (x as f32 - cx).powi(2) + (y as f32 - cy).powi(2);
        Luma([(220.0 - 180.0 * (-d2 / (2.0 * s * s)).exp()).round() as u8])
    })
}

/// Deterministic smooth texture: a sum of blobs of several sizes.
fn texture(w: u32, h: u32) -> GrayImage {
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) as f32) / (1u64 << 31) as f32
    };
    let blobs: Vec<(f32, f32, f32, f32)> = (0..150)
        .map(|_| {
            (
                next() * w as f32,
                next() * h as f32,
                1.0 + 6.0 * next(),
                if next() > 0.5 { 90.0 } else { -90.0 },
            )
        })
        .collect();
    GrayImage::from_fn(w, h, |x, y| {
        let mut v = 128.0;
        for &(bx, by, s, a) in &blobs {
            let d2 = (x as f32 - bx).powi(2) + (y as f32 - by).powi(2);
            v += a * (-d2 / (2.0 * s * s)).exp();
        }
        Luma([v.clamp(0.0, 255.0).round() as u8])
    })
}

fn nearest(f: &[Keypoint], x: f32, y: f32) -> Option<&Keypoint> {
    f.iter().min_by(|a, b| {
        let da = (a.x - x).powi(2) + (a.y - y).powi(2);
        let db = (b.x - x).powi(2) + (b.y - y).powi(2);
        da.total_cmp(&db)
    })
}

#[test]
fn blob_is_found_at_its_sigma() {
    // The scale-normalized Laplacian of a Gaussian blob of std s peaks at sigma = s, and the
    // DoG approximates it, so the keypoint's scale should match the blob's sigma.
    for s in [3.0f32, 5.0, 8.0] {
        let img = blob(128, 128, 64.0, 60.0, s);
        let f = sift(&img, &SiftParams::default()).unwrap();
        let k = nearest(&f.keypoints, 64.0, 60.0).unwrap();
        assert!(
            (k.x - 64.0).abs() < 0.3 && (k.y - 60.0).abs() < 0.3,
            "{k:?}"
        );
        assert!((k.scale / s - 1.0).abs() < 0.12, "blob sigma {s}: {k:?}");
    }
}

#[test]
fn rotating_the_image_by_90_degrees_rotates_angles_by_90_degrees() {
    let img = texture(121, 97);
    // rotate90: input (x, y) -> output (h - 1 - y, x); a direction (dx, dy) -> (-dy, dx),
    // which is +90 degrees in the y-down angle convention.
    let rot = image::imageops::rotate90(&img);
    let p = SiftParams::default();
    let a = sift(&img, &p).unwrap().keypoints;
    let b = sift(&rot, &p).unwrap().keypoints;
    assert!(a.len() > 20, "{}", a.len());
    let h = img.height() as f32;
    let tau = std::f32::consts::TAU;
    // Octave -1 (the doubled image) commutes exactly with the rotation; coarser octaves
    // subsample even pixels, whose phase the rotation changes, so they agree to a few degrees.
    let (mut exact, mut n_exact, mut close, mut n_all) = (0, 0, 0, 0);
    for k in &a {
        let (x, y) = (h - 1.0 - k.y, k.x);
        let expect = (k.angle + std::f32::consts::FRAC_PI_2).rem_euclid(tau);
        let best = b
            .iter()
            .filter(|q| (q.x - x).hypot(q.y - y) < 0.5 && (q.scale / k.scale - 1.0).abs() < 0.05)
            .map(|q| {
                let d = (q.angle - expect).rem_euclid(tau);
                d.min(tau - d)
            })
            .fold(f32::INFINITY, f32::min);
        n_all += 1;
        if best < 5f32.to_radians() {
            close += 1;
        }
        if k.octave == -1 {
            n_exact += 1;
            if best < 0.01f32.to_radians() {
                exact += 1;
            }
        }
    }
    assert!(n_exact >= 5, "{n_exact}");
    assert_eq!(exact, n_exact);
    assert!(close as f32 >= 0.85 * n_all as f32, "{close}/{n_all}");
}

#[test]
fn constant_patch_has_zero_descriptor_and_no_keypoints() {
    let mut p = Plane::new(40, 40);
    p.data.fill(77.0);
    let d = float_descriptor(&p, 20.0, 20.0, 45.0, 2.0);
    assert!(d.iter().all(|&v| v == 0.0));
    assert_eq!(quantise(&d), [0u8; DESCRIPTOR_LEN]);
    let img = GrayImage::from_pixel(64, 48, Luma([77]));
    assert!(
        sift(&img, &SiftParams::default())
            .unwrap()
            .keypoints
            .is_empty()
    );
}

/// Regression (found by `beobot keypoints` on the RGB graf img1): a sample whose row bin is
/// just under 4 rounded up to 5 in `rbin + 1`, indexing past the histogram.
#[test]
fn descriptor_bins_just_below_the_edge_stay_in_range() {
    let mut p = Plane::new(48, 48);
    for y in 0..48 {
        for x in 0..48 {
            p.data[y * 48 + x] = ((x * 7 + y * 13) % 17) as f32 * 10.0;
        }
    }
    // rbin = i / (3 scl) + 1.5 sits within an ulp of 4 when 3 scl = i / 2.5.
    for i in 1..=8 {
        let mut scl = i as f32 / 2.5 / 3.0;
        for _ in 0..60 {
            for ori in [0.0, 90.0, 180.0, 270.0] {
                let d = float_descriptor(&p, 24.0, 24.0, ori, scl);
                assert!(d.iter().all(|v| v.is_finite()));
            }
            scl = f32::from_bits(scl.to_bits() - 1);
        }
    }
}

#[test]
fn a_ramp_has_one_orientation_bin_in_every_cell() {
    // Intensity rising to the right: every gradient points at 0 degrees, so each spatial cell
    // puts its whole mass in orientation bin 0 (up to the trilinear spill into bin 1, which is
    // zero because the angle is exactly on bin 0).
    let mut p = Plane::new(60, 60);
    for y in 0..60 {
        for x in 0..60 {
            p.data[y * 60 + x] = x as f32;
        }
    }
    let d = float_descriptor(&p, 30.0, 30.0, 0.0, 2.0);
    for cell in 0..16 {
        for bin in 1..8 {
            assert_eq!(d[cell * 8 + bin], 0.0, "cell {cell} bin {bin}");
        }
        assert!(d[cell * 8] > 0.0);
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let p = SiftParams::default();
    assert!(matches!(
        sift(&GrayImage::new(0, 5), &p),
        Err(VisionError::EmptyImage { .. })
    ));
    assert!(matches!(
        sift(&GrayImage::new(11, 50), &p),
        Err(VisionError::TooSmall { .. })
    ));
    let bad = SiftParams {
        sigma: f32::NAN,
        ..p
    };
    assert!(matches!(
        sift(&GrayImage::new(50, 50), &bad),
        Err(VisionError::InvalidParameter { name: "sigma", .. })
    ));
}

#[test]
fn max_features_keeps_the_strongest() {
    let img = texture(96, 96);
    let all = sift(&img, &SiftParams::default()).unwrap();
    let top = sift(
        &img,
        &SiftParams {
            max_features: 5,
            ..SiftParams::default()
        },
    )
    .unwrap();
    assert_eq!(top.keypoints.len(), 5);
    let mut r: Vec<f32> = all.keypoints.iter().map(|k| k.response).collect();
    r.sort_by(|a, b| b.total_cmp(a));
    assert_eq!(top.keypoints[4].response, r[4]);
}

#[test]
fn parallel_matches_serial_on_a_real_image() {
    // graf img1 cropped to 400x300: several extremum bands and blur row splits per octave.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/keypoints/img1.png"
    );
    let img = image::open(path).expect("testdata").to_luma8();
    let img = image::imageops::crop_imm(&img, 200, 150, 400, 300).to_image();
    let p = SiftParams::default();
    let a = sift(&img, &p).unwrap();
    assert!(a.keypoints.len() > 300, "{}", a.keypoints.len());
    assert_eq!(a, sift_parallel(&img, &p).unwrap());
}

fn arbitrary_gray(max: u32) -> impl Strategy<Value = GrayImage> {
    (0..max, 0..max).prop_flat_map(|(w, h)| {
        proptest::collection::vec(any::<u8>(), (w * h) as usize)
            .prop_map(move |v| GrayImage::from_raw(w, h, v).expect("sized"))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn no_panic_on_any_size_and_descriptors_are_unit_norm(img in arbitrary_gray(48)) {
        match extract(&img, &SiftParams::default(), false) {
            Ok((kps, floats)) => {
                prop_assert_eq!(kps.len(), floats.len());
                for (k, d) in kps.iter().zip(&floats) {
                    prop_assert!(k.x >= -0.5 && k.x <= img.width() as f32 - 0.5);
                    prop_assert!(k.y >= -0.5 && k.y <= img.height() as f32 - 0.5);
                    prop_assert!(k.angle >= 0.0 && k.angle < std::f32::consts::TAU);
                    let n = d.iter().map(|v| v * v).sum::<f32>().sqrt();
                    prop_assert!((n - 1.0).abs() < 1e-4 || n == 0.0, "norm {}", n);
                    prop_assert!(d.iter().all(|&v| v >= 0.0));
                }
            }
            Err(e) => {
                let typed = matches!(e, VisionError::EmptyImage { .. } | VisionError::TooSmall { .. });
                prop_assert!(typed, "unexpected error {:?}", e);
            }
        }
    }

    #[test]
    fn parallel_matches_serial(img in arbitrary_gray(40)) {
        let p = SiftParams::default();
        prop_assert_eq!(sift(&img, &p), sift_parallel(&img, &p));
    }
}
