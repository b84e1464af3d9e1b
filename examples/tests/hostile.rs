//! The binary on careless and hostile input: each case ends in a clear error or a correct
//! result, quickly and in bounded memory (one test per class of defect).

mod common;

use std::io::Write;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{BIN, records, repo, run, stderr, tmp};

const FRAME: &str = "examples/assets/frames/Seq05VD_f03420.jpg";

/// Runs the binary and fails the test if it has not finished within `limit`.
fn run_within(args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn beobot");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("beobot {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn write_png(path: &std::path::Path, w: u32, h: u32) {
    image::RgbImage::from_fn(w, h, |x, y| image::Rgb([(x * 7) as u8, (y * 3) as u8, 90]))
        .save(path)
        .unwrap();
}

/// Class 1: a 21-byte PNM declaring 100000 x 100000 pixels is refused from its header by
/// every image subcommand, and `--max-pixels` sets the budget.
#[test]
fn pixel_budget_is_checked_from_the_header() {
    let d = tmp("budget");
    let huge = d.join("huge.ppm");
    std::fs::write(&huge, b"P6\n100000 100000\n255\n").unwrap();
    let huge = huge.to_str().unwrap();
    for sub in [
        "saliency",
        "gist",
        "road",
        "segment",
        "keypoints",
        "pipeline",
    ] {
        let out = run_within(&[sub, huge], Duration::from_secs(20));
        assert!(!out.status.success(), "{sub}");
        let err = stderr(&out);
        assert!(
            err.contains("10000000000 pixels") && err.contains("--max-pixels"),
            "{sub}: {err}"
        );
    }
    let out = run_within(&["match", huge, huge], Duration::from_secs(20));
    assert!(stderr(&out).contains("10000000000 pixels"));

    let small = d.join("small.png");
    write_png(&small, 100, 80);
    let small = small.to_str().unwrap();
    let out = run(&["segment", "--max-pixels", "7999", small]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("100x80 = 8000 pixels"),
        "{}",
        stderr(&out)
    );
    let out = run(&["segment", "--max-pixels", "8000", small]);
    assert!(out.status.success(), "{}", stderr(&out));
}

/// Class 1: size caps that could be switched off or set absurdly are bounded.
#[test]
fn size_flags_are_bounded() {
    let frame = repo(FRAME);
    let frame = frame.to_str().unwrap();
    for args in [
        &["saliency", "--max-side", "0", frame][..],
        &["gist", "--max-side", "0", frame],
        &["saliency", "--max-side", "100000", frame],
        &["road", "--work-width", "0", frame],
        &["road", "--work-width", "1000000", frame],
        &["segment", "--max-pixels", "0", frame],
    ] {
        let out = run(args);
        assert!(!out.status.success(), "{args:?} accepted");
        assert!(
            stderr(&out).contains("invalid value"),
            "{args:?}: {}",
            stderr(&out)
        );
    }
}

/// Class 1 / 5: `pipeline` refuses a 64x6000 frame instead of upscaling it to 320x30000.
#[test]
fn pipeline_refuses_needle_frames() {
    let d = tmp("needle");
    let tall = d.join("tall.png");
    write_png(&tall, 64, 6000);
    let out = run_within(
        &["pipeline", tall.to_str().unwrap()],
        Duration::from_secs(20),
    );
    assert!(!out.status.success());
    assert!(stderr(&out).contains("1:4 to 2:1"), "{}", stderr(&out));
}

/// Class 5: a JPEG cut in half is an error, not an image with a grey half.
#[test]
fn truncated_jpeg_is_an_error() {
    let d = tmp("truncated");
    let bytes = std::fs::read(repo(FRAME)).unwrap();
    let half = d.join("half.jpg");
    std::fs::write(&half, &bytes[..bytes.len() / 2]).unwrap();
    for sub in ["gist", "road", "pipeline"] {
        let out = run(&[sub, half.to_str().unwrap()]);
        assert!(!out.status.success(), "{sub}");
        assert!(
            stderr(&out).contains("truncated"),
            "{sub}: {}",
            stderr(&out)
        );
        assert!(records(&out).is_empty());
    }
}

/// Class 4: link cycles (`l -> .`, `up -> ..`) are walked once per real folder and file, and
/// a FIFO with an image name is skipped with a note instead of blocking the walk.
#[cfg(unix)]
#[test]
fn folder_walk_visits_each_real_file_once_and_never_blocks() {
    use std::os::unix::fs::symlink;
    let d = tmp("walk");
    let sub = d.join("sub");
    std::fs::create_dir(&sub).unwrap();
    std::fs::copy(repo(FRAME), d.join("a.jpg")).unwrap();
    std::fs::copy(repo(FRAME), sub.join("b.jpg")).unwrap();
    symlink(".", d.join("l1")).unwrap();
    symlink(".", d.join("l2")).unwrap();
    symlink("..", sub.join("up")).unwrap();
    symlink("a.jpg", d.join("link.jpg")).unwrap();
    symlink("missing.jpg", d.join("broken.jpg")).unwrap();
    let fifo = d.join("pipe.png");
    let status = Command::new("mkfifo").arg(&fifo).status();
    let have_fifo = status.is_ok_and(|s| s.success());
    let out = run_within(&["gist", d.to_str().unwrap()], Duration::from_secs(60));
    let names: Vec<String> = records(&out)
        .iter()
        .map(|r| r["image"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(names.len(), 2, "each real file once: {names:?}");
    assert!(
        names[0].ends_with("a.jpg") && names[1].ends_with("b.jpg"),
        "{names:?}"
    );
    assert!(out.status.success(), "{}", stderr(&out));
    if have_fifo {
        assert!(stderr(&out).contains("pipe.png: not a regular file (a FIFO)"));
        // Named explicitly, it is an error, still without blocking.
        let out = run_within(&["gist", fifo.to_str().unwrap()], Duration::from_secs(20));
        assert!(!out.status.success());
        assert!(stderr(&out).contains("not a regular file"));
    }
}

/// Class 5: Lowe's ratio and the RANSAC threshold outside their ranges are refused.
#[test]
fn match_refuses_ratios_outside_0_1() {
    let frame = repo(FRAME);
    let frame = frame.to_str().unwrap();
    for (flag, v) in [
        ("--ratio", "2"),
        ("--ratio", "-1"),
        ("--ratio", "0"),
        ("--ratio", "NaN"),
        ("--threshold", "-3"),
        ("--threshold", "inf"),
    ] {
        let arg = format!("{flag}={v}");
        let out = run(&["match", &arg, frame, frame]);
        assert!(!out.status.success(), "{flag} {v}");
        assert!(
            stderr(&out).contains("invalid value"),
            "{flag} {v}: {}",
            stderr(&out)
        );
    }
}

/// Class 5: an output that cannot be written stops the run with that error; it is not
/// counted as an input failure while processing goes on.
#[cfg(target_os = "linux")]
#[test]
fn output_write_errors_stop_the_run() {
    let frame = repo(FRAME);
    let frame = frame.to_str().unwrap();
    let frames = [frame; 8];
    let mut args = vec!["gist", "--out", "/dev/full"];
    args.extend(frames);
    let out = run(&args);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("cannot write output"), "{err}");
    assert!(!err.contains("input(s) failed"), "{err}");
    assert_eq!(err.matches("error:").count(), 1, "{err}");
}

/// Class 5: `plan` keeps A*'s reason for a scenario it cannot solve.
#[test]
fn plan_reports_why_a_scenario_has_no_path() {
    let d = tmp("plan-reason");
    let map = d.join("m.map");
    std::fs::write(
        &map,
        "type octile\nheight 3\nwidth 4\nmap\n.@..\n.@..\n.@..\n",
    )
    .unwrap();
    let scen = d.join("m.scen");
    let mut f = std::fs::File::create(&scen).unwrap();
    writeln!(f, "version 1").unwrap();
    writeln!(f, "0\tm.map\t4\t3\t0\t0\t3\t2\t0").unwrap();
    writeln!(f, "0\tm.map\t4\t3\t0\t0\t1\t1\t0").unwrap();
    writeln!(f, "0\tm.map\t4\t3\t1\t0\t0\t2\t0").unwrap();
    drop(f);
    let out = run(&[
        "plan",
        "--map",
        map.to_str().unwrap(),
        "--scen",
        scen.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let recs = records(&out);
    assert!(recs[0]["length"].is_null());
    assert!(
        recs[0]["reason"].as_str().unwrap().contains("unreachable"),
        "{}",
        recs[0]
    );
    assert!(
        recs[1]["reason"]
            .as_str()
            .unwrap()
            .contains("goal (1, 1) is blocked"),
        "{}",
        recs[1]
    );
    let start_blocked = recs[2]["reason"].as_str().unwrap();
    assert!(
        start_blocked.contains("start") && start_blocked.contains("blocked"),
        "{}",
        recs[2]
    );
}

/// Class 2: `plan` reads bounded text: a device or a FIFO is refused rather than read forever.
#[cfg(unix)]
#[test]
fn plan_refuses_non_regular_files() {
    let out = run_within(&["plan", "--map", "/dev/zero"], Duration::from_secs(20));
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("not a regular file"),
        "{}",
        stderr(&out)
    );
}

/// Class 5: a scenario file without a `version` line reports the true line of a scenario
/// outside the map it is run on (the scenario declares a larger map; the tool used to assume
/// a version line and said line 3).
#[test]
fn plan_names_the_true_line_of_a_bad_scenario() {
    let d = tmp("plan-line");
    let scen = d.join("arena.scen");
    std::fs::write(
        &scen,
        "0\tarena.map\t49\t49\t1\t1\t2\t2\t1\n0\tarena.map\t99\t99\t1\t1\t60\t2\t1\n",
    )
    .unwrap();
    let map = repo("testdata/planning/arena.map");
    let out = run(&[
        "plan",
        "--map",
        map.to_str().unwrap(),
        "--scen",
        scen.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("(line 2)"), "{err}");
}
