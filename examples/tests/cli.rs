//! Runs the `beobot` binary on the bundled data for every subcommand and checks the JSON fields
//! and types the issues specify, the demo report, and the error paths.

mod common;

use std::process::Output;

use common::{frames, records, repo, run, stderr, tmp};
use serde_json::Value;

fn is_num(v: &Value) -> bool {
    v.is_number()
}

fn is_pt(v: &Value) -> bool {
    v.as_array()
        .is_some_and(|a| a.len() == 2 && a.iter().all(is_num))
}

fn rows(v: &Value, k: usize) -> bool {
    v.as_array().is_some_and(|a| {
        a.iter().all(|r| {
            r.as_array()
                .is_some_and(|r| r.len() == k && r.iter().all(is_num))
        })
    })
}

fn opt(v: &Value, f: impl Fn(&Value) -> bool) -> bool {
    v.is_null() || f(v)
}

/// Runs `args` followed by the two bundled frames and asserts success.
fn run_on_frames(args: &[&str]) -> Output {
    let f = frames();
    let mut all = args.to_vec();
    all.extend(f.iter().map(String::as_str));
    let out = run(&all);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn every_subcommand_has_help() {
    for sub in [
        "plan",
        "saliency",
        "gist",
        "road",
        "segment",
        "keypoints",
        "match",
        "decode",
        "pipeline",
        "demo",
        "simulate",
        "params",
    ] {
        let out = run(&[sub, "--help"]);
        assert!(out.status.success(), "{sub} --help");
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
}

#[test]
fn plan_records_and_summary() {
    let map = repo("testdata/planning/arena.map");
    let out = run(&["plan", "--map", map.to_str().unwrap()]);
    assert!(out.status.success());
    let recs = records(&out);
    assert_eq!(recs.len(), 161);
    for r in &recs[..160] {
        assert!(
            r["start"]
                .as_array()
                .is_some_and(|a| a.len() == 2 && a.iter().all(|v| v.is_u64()))
        );
        assert!(r["goal"].as_array().is_some_and(|a| a.len() == 2));
        assert!(opt(&r["length"], is_num));
        assert!(r["expanded"].is_u64() && is_num(&r["micros"]));
    }
    let s = &recs[160]["summary"];
    assert_eq!(s["scenarios"], 160);
    assert_eq!(s["solved"], 160);
    assert!(is_num(&s["total_micros"]));
}

#[test]
fn plan_reports_the_bad_file_and_line() {
    let d = tmp("badmap");
    let bad = d.join("bad.map");
    std::fs::write(&bad, "type octile\nheight 2\nwidth 2\nmap\n..\n.x\n").unwrap();
    let out = run(&[
        "plan",
        "--map",
        bad.to_str().unwrap(),
        "--scen",
        "/nonexistent.scen",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.map") && err.contains("line 6"), "{err}");
}

#[test]
fn saliency_and_gist_formats() {
    let d = tmp("maps");
    let out = run_on_frames(&["saliency", "--maps", d.to_str().unwrap()]);
    let recs = records(&out);
    assert_eq!(recs.len(), 2);
    for r in &recs {
        assert!(r["image"].is_string() && r["width"] == 320 && r["height"] == 240);
        assert!(rows(&r["points"], 3) && rows(&r["regions"], 4) && is_num(&r["millis"]));
    }
    assert!(
        std::fs::read_dir(&d).unwrap().count() >= 2,
        "one map PNG per input"
    );
    let recs = records(&run_on_frames(&["gist"]));
    assert!(
        recs.iter()
            .all(|r| r["gist"].as_array().is_some_and(|g| g.len() == 544))
    );
}

#[test]
fn road_and_segment_formats() {
    let out = run_on_frames(&["road", "--sequence"]);
    for r in records(&out) {
        assert!(r["image"].is_string() && r["width"].is_u64() && r["height"].is_u64());
        assert!(opt(&r["vp"], is_pt));
        for k in ["left", "right"] {
            assert!(opt(&r[k], |v| v
                .as_array()
                .is_some_and(|a| a.len() == 2 && a.iter().all(is_pt))));
        }
        assert!(opt(&r["center_x"], is_num) && opt(&r["heading_deg"], is_num));
        assert!(is_num(&r["millis"]));
    }
    let d = tmp("labels");
    let out = run_on_frames(&["segment", "--labels", d.to_str().unwrap()]);
    for r in records(&out) {
        assert!(r["segments"].as_u64().is_some_and(|n| n > 0) && is_num(&r["millis"]));
    }
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 2);
}

#[test]
fn keypoints_and_match_formats() {
    let (a, b) = (
        repo("testdata/keypoints/img1.png"),
        repo("testdata/keypoints/img2.png"),
    );
    let out = run(&["keypoints", a.to_str().unwrap()]);
    assert!(out.status.success());
    let r = &records(&out)[0];
    assert!(rows(&r["keypoints"], 4) && !r["keypoints"].as_array().unwrap().is_empty());
    let out = run(&["match", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(out.status.success());
    let r = &records(&out)[0];
    assert!(rows(&r["matches"], 4));
    assert!(opt(&r["homography"], |h| h
        .as_array()
        .is_some_and(|h| h.len() == 9)));
    assert!(r["inliers"].is_u64() && is_num(&r["millis"]));
}

#[test]
fn decode_formats_end_with_a_summary() {
    for (proto, file) in [
        ("nmea", "testdata/hw/gps_nmea/bu353s4.log"),
        ("scip", "testdata/hw/hokuyo/example_utm_30lx.rx.bin"),
        (
            "gx2",
            "testdata/hw/microstrain_3dmgx2/gx2_wireless_capture.bin",
        ),
    ] {
        let out = run(&["decode", proto, repo(file).to_str().unwrap()]);
        assert!(out.status.success(), "{proto}");
        let recs = records(&out);
        assert!(recs.len() >= 2, "{proto}: messages then summary");
        let s = &recs.last().unwrap()["summary"];
        for k in ["messages", "bad_checksum", "truncated", "skipped_bytes"] {
            assert!(s[k].is_u64(), "{proto} summary {k}");
        }
        assert!(recs[..recs.len() - 1].iter().all(|r| r["type"].is_string()));
    }
}

#[test]
fn decode_scip_prints_laser_scans_the_grids_take() {
    let file = repo("testdata/hw/hokuyo/example_utm_30lx.rx.bin");
    let out = run(&["decode", "scip", "--laser-scan", file.to_str().unwrap()]);
    assert!(out.status.success());
    let recs = records(&out);
    let scans: Vec<&Value> = recs.iter().filter(|r| r["type"] == "laser_scan").collect();
    assert!(!scans.is_empty());
    for s in scans {
        // beobot-map's LaserScan, as its serde form: it must load back into one.
        let fields: serde_json::Map<String, Value> = [
            "ranges",
            "angles",
            "min_range",
            "max_range",
            "no_return_distance",
        ]
        .iter()
        .map(|k| (k.to_string(), s[*k].clone()))
        .collect();
        let scan: beobot_map::grid::LaserScan =
            serde_json::from_value(Value::Object(fields)).expect("a LaserScan");
        scan.validate().unwrap();
        // UTM-30LX: 1081 beams over 270 degrees, DMIN 23 mm, DMAX 60 m.
        assert_eq!(scan.ranges.len(), 1081);
        assert!((scan.angles[0] + 135f32.to_radians()).abs() < 1e-5);
        assert!((scan.angles[1080] - 135f32.to_radians()).abs() < 1e-5);
        assert_eq!((scan.min_range, scan.max_range), (0.023, 60.0));
        assert!(scan.ranges.iter().filter(|r| scan.is_return(**r)).count() > 500);
    }
}

#[test]
fn pipeline_records_carry_stage_timings() {
    let d = tmp("overlay");
    let out = run_on_frames(&["pipeline", "--overlay", d.to_str().unwrap()]);
    let recs = records(&out);
    assert_eq!(recs.len(), 2);
    for r in &recs {
        assert!(rows(&r["points"], 3) && rows(&r["regions"], 4));
        assert_eq!(r["gist"].as_array().map(Vec::len), Some(544));
        for k in ["resize", "front_end", "road_hough", "road_fused", "overlay"] {
            assert!(is_num(&r["timings_ms"][k]), "timing {k}");
        }
    }
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 2);
}

#[test]
fn demo_report_references_only_files_that_exist() {
    let d = tmp("demo");
    let out = run(&["demo", "--out", d.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("report.html"));
    let html = std::fs::read_to_string(d.join("report.html")).unwrap();
    let mut refs = 0;
    for part in html.split("src=\"").skip(1) {
        let file = &part[..part.find('"').unwrap()];
        assert!(d.join(file).is_file(), "report references missing {file}");
        refs += 1;
    }
    assert!(refs >= 5, "overlays and plan image referenced ({refs})");
    assert!(html.contains("<svg") && html.contains("<table"));
}

#[test]
fn folder_with_a_bad_file_processes_the_rest_and_fails() {
    let d = tmp("folder");
    std::fs::copy(
        repo("examples/assets/frames/Seq05VD_f03420.jpg"),
        d.join("a.jpg"),
    )
    .unwrap();
    std::fs::write(d.join("b.png"), b"\x89PNG\r\n\x1a\nnot really a png").unwrap();
    std::fs::copy(
        repo("examples/assets/frames/Seq05VD_f03900.jpg"),
        d.join("c.jpg"),
    )
    .unwrap();
    let out = run(&["gist", d.to_str().unwrap()]);
    assert!(!out.status.success(), "a bad file makes the run fail");
    let recs = records(&out);
    assert_eq!(recs.len(), 2, "the two good files were processed");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("b.png"), "the bad file is named: {err}");
}

#[test]
fn missing_file_is_named() {
    let out = run(&["saliency", "/no/such/image.png"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/image.png"));
    let out = run(&["decode", "nmea", "/no/such/log"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/log"));
}

#[test]
fn simulate_camera_mode_drives_a_hand_written_world() {
    // The rendered view and the Hough road recognizer steer instead of the abstract sensor;
    // the summary has the same fields.
    let world = repo("testdata/sim/corner.json");
    let out = run(&[
        "simulate",
        "--world",
        world.to_str().unwrap(),
        "--camera",
        "--seed",
        "1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let recs = records(&out);
    assert_eq!(recs.len(), 1);
    let r = &recs[0];
    assert!(r["reached"].as_bool().unwrap(), "{r}");
    assert_eq!(r["collisions"], 0, "{r}");
    assert!(r["lateral_median_m"].as_f64().unwrap() <= 0.5, "{r}");
}

#[test]
fn simulate_lists_drives_and_refuses_bad_worlds() {
    let out = run(&["simulate", "--list"]);
    assert!(out.status.success());
    let worlds = records(&out);
    assert_eq!(worlds.len(), 3);
    assert!(
        worlds
            .iter()
            .all(|w| w["world"].is_string() && w["routes"].is_array())
    );

    let world = repo("testdata/sim/corner.json");
    let d = tmp("simulate");
    let (plot, steps) = (d.join("t.svg"), d.join("steps.jsonl"));
    let out = run(&[
        "simulate",
        "--world",
        world.to_str().unwrap(),
        "--route",
        "corner",
        "--seed",
        "2",
        "--plot",
        plot.to_str().unwrap(),
        "--steps",
        steps.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let recs = records(&out);
    assert_eq!(recs.len(), 1);
    let r = &recs[0];
    for k in ["world", "route", "crowd"] {
        assert!(r[k].is_string(), "{k}");
    }
    assert!(r["reached"].as_bool().unwrap(), "{r}");
    assert_eq!(r["collisions"], 0);
    for k in [
        "distance_m",
        "sim_s",
        "wall_s",
        "loc_error_median_m",
        "loc_error_p95_m",
        "lateral_median_m",
    ] {
        assert!(is_num(&r[k]), "{k}");
    }
    assert!(std::fs::read_to_string(&plot).unwrap().starts_with("<svg"));
    let first = std::fs::read_to_string(&steps).unwrap();
    let step: Value = serde_json::from_str(first.lines().next().unwrap()).unwrap();
    assert!(step["pose"].is_array() && step["mode"].is_string());

    let out = run(&["simulate", "--builtin", "nowhere"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("library"));
    let out = run(&[
        "simulate",
        "--world",
        world.to_str().unwrap(),
        "--route",
        "x",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("corner"));
    let bad = d.join("bad.json");
    let text = std::fs::read_to_string(&world)
        .unwrap()
        .replace("\"width_m\": 5.0}", "\"width_m\": -5.0}");
    std::fs::write(&bad, text).unwrap();
    let out = run(&["simulate", "--world", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("corridors[0].width_m"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
