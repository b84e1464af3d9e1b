//! `beobot params SUBCOMMAND` and `--params FILE.json`: the defaults print as JSON, a file
//! of them reproduces the default run, an edited one changes the result, a misspelt field is
//! refused by name; and the demo without its sample data.

mod common;

use common::{frames, records, repo, run, stderr, tmp};
use serde_json::Value;

/// `beobot params SUB [extra]` as JSON.
fn defaults(sub: &str, extra: &[&str]) -> Value {
    let mut args = vec!["params", sub];
    args.extend_from_slice(extra);
    let out = run(&args);
    assert!(out.status.success(), "params {sub}: {}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("params {sub}: {e}"))
}

/// Runs `args` + the two frames; the records without their timings.
fn road_records(args: &[&str]) -> Vec<Value> {
    let f = frames();
    let mut all = args.to_vec();
    all.extend(f.iter().map(String::as_str));
    let out = run(&all);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    records(&out)
        .into_iter()
        .map(|mut r| {
            r.as_object_mut().unwrap().remove("millis");
            r
        })
        .collect()
}

#[test]
fn every_subcommand_with_parameters_prints_them() {
    for sub in [
        "plan",
        "saliency",
        "gist",
        "road",
        "segment",
        "keypoints",
        "match",
        "pipeline",
        "simulate",
        "decode",
        "demo",
    ] {
        let v = defaults(sub, &[]);
        assert!(v.is_object() && !v.as_object().unwrap().is_empty(), "{sub}");
    }
    assert_eq!(defaults("segment", &[])["k"], 400.0, "dissertation 4.2.1");
    assert_eq!(defaults("match", &[])["ratio"], 0.8, "Lowe 2004");
    let road = defaults("road", &["--method", "gabor"]);
    assert!(road["method"]["Gabor"].is_array(), "{road}");
    assert_eq!(road["camera"]["hfov_deg"], 54.0);
    // The demo's sections hold the same objects as their own subcommands.
    let demo = defaults("demo", &[]);
    assert_eq!(demo["plan"], defaults("plan", &[]));
    assert_eq!(demo["simulate"], defaults("simulate", &[]));
    assert_eq!(defaults("decode", &[])["nmea_max_sentence_bytes"], 256);
}

#[test]
fn decode_params_set_the_framers_limits() {
    let log = repo("testdata/hw/gps_nmea/bu353s4.log");
    let log = log.to_str().unwrap();
    let summary = |extra: &[&str]| -> Value {
        let mut args = vec!["decode", "nmea", log];
        args.extend_from_slice(extra);
        let out = run(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        records(&out).last().unwrap()["summary"].clone()
    };
    let d = tmp("decode-params");
    let file = d.join("short.json");
    // Shorter than most sentences of the log: they are dropped as malformed.
    std::fs::write(&file, r#"{"nmea_max_sentence_bytes": 16}"#).unwrap();
    let default = summary(&[]);
    let short = summary(&["--params", file.to_str().unwrap()]);
    assert!(
        short["messages"].as_u64() < default["messages"].as_u64(),
        "{short} vs {default}"
    );
    std::fs::write(&file, r#"{"nmea_max_sentence_bytes": 4}"#).unwrap();
    let out = run(&["decode", "nmea", log, "--params", file.to_str().unwrap()]);
    assert!(
        !out.status.success() && stderr(&out).contains("nmea_max_sentence_bytes"),
        "{}",
        stderr(&out)
    );
    assert!(out.stdout.is_empty(), "refused before decoding");
}

#[test]
fn road_params_file_reproduces_then_edited_changes_the_result() {
    let d = tmp("road-params");
    let mut p = defaults("road", &[]);
    let same = d.join("same.json");
    std::fs::write(&same, p.to_string()).unwrap();
    let base = road_records(&["road"]);
    assert!(base.iter().any(|r| !r["heading_deg"].is_null()), "{base:?}");
    assert_eq!(
        road_records(&["road", "--params", same.to_str().unwrap()]),
        base
    );

    // The printed file leaves out what follows the camera and the work size, so an edited
    // lens in the full file moves every camera-derived default, as a partial file does: the
    // same VPs read as larger angles.
    assert!(p["method"]["Hough"]["vp"].get("focal_px").is_none(), "{p}");
    assert!(p["method"]["Hough"].get("geometry").is_none(), "{p}");
    assert_eq!(p["method"]["Hough"]["vp"]["step_deg"], 1.0, "kept: {p}");
    let total = |rs: &[Value]| -> f64 {
        rs.iter()
            .filter_map(|r| r["heading_deg"].as_f64())
            .map(f64::abs)
            .sum()
    };
    p["camera"]["hfov_deg"] = 80.0.into();
    let wide = d.join("wide.json");
    std::fs::write(&wide, p.to_string()).unwrap();
    let edited = road_records(&["road", "--params", wide.to_str().unwrap()]);
    assert!(
        total(&edited) > 1.2 * total(&base),
        "{edited:?} vs {base:?}"
    );
    let part = d.join("part.json");
    std::fs::write(&part, r#"{"camera": {"hfov_deg": 80}}"#).unwrap();
    let partial = road_records(&["road", "--params", part.to_str().unwrap()]);
    assert_eq!(partial, edited);

    // At another work size the printed file still gives the defaults there; a file printed
    // for one work size pins its fields to that size.
    let small = ["road", "--work-width", "160"];
    let small_base = road_records(&small);
    let with_file = road_records(&[&small[..], &["--params", same.to_str().unwrap()]].concat());
    assert_eq!(with_file, small_base);
    let pinned = defaults("road", &["--work-width", "320", "--work-height", "240"]);
    assert_eq!(
        pinned["method"]["Hough"]["vp"]["horizon_y"], 130.0,
        "{pinned}"
    );
    let pinned_file = d.join("pinned.json");
    std::fs::write(&pinned_file, pinned.to_string()).unwrap();
    let frozen = road_records(&[&small[..], &["--params", pinned_file.to_str().unwrap()]].concat());
    assert_ne!(frozen, small_base);
}

#[test]
fn misspelt_or_malformed_params_are_refused_by_name() {
    let d = tmp("bad-params");
    let bad = d.join("bad.json");
    std::fs::write(&bad, r#"{"camera": {"hfov": 80}}"#).unwrap();
    let f = frames();
    let out = run(&["road", "--params", bad.to_str().unwrap(), &f[0]]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("camera.hfov"), "{}", stderr(&out));
    assert!(out.stdout.is_empty(), "nothing processed with a bad file");

    std::fs::write(&bad, r#"{"sigma": "wide"}"#).unwrap();
    let out = run(&["segment", "--params", bad.to_str().unwrap(), &f[0]]);
    assert!(!out.status.success() && stderr(&out).contains("bad.json"));

    std::fs::write(&bad, "{").unwrap();
    let out = run(&["keypoints", "--params", bad.to_str().unwrap(), &f[0]]);
    assert!(!out.status.success() && stderr(&out).contains("not valid JSON"));

    // A value the algorithm refuses is refused before any work.
    std::fs::write(&bad, r#"{"ratio": 2}"#).unwrap();
    let (a, b) = (&f[0], &f[1]);
    let out = run(&["match", "--params", bad.to_str().unwrap(), a, b]);
    assert!(
        !out.status.success() && stderr(&out).contains("ratio"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn flags_override_the_params_file() {
    let d = tmp("segment-params");
    let file = d.join("k.json");
    std::fs::write(&file, r#"{"k": 5000}"#).unwrap();
    let f = frames();
    let segments = |args: &[&str]| -> u64 {
        let mut all = vec!["segment"];
        all.extend_from_slice(args);
        all.push(&f[0]);
        let out = run(&all);
        assert!(out.status.success(), "{}", stderr(&out));
        records(&out)[0]["segments"].as_u64().unwrap()
    };
    let default = segments(&[]);
    let coarse = segments(&["--params", file.to_str().unwrap()]);
    assert!(
        coarse < default,
        "k 5000 merges more: {coarse} vs {default}"
    );
    assert_eq!(
        segments(&["--params", file.to_str().unwrap(), "--k", "400"]),
        default
    );
}

#[test]
fn demo_without_its_samples_says_so_and_writes_the_rest() {
    let d = tmp("demo-no-assets");
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    // `beobot demo --out d/OUT --assets EMPTY EXTRA…`.
    let demo = |out: &str, extra: &[&str]| {
        let out = d.join(out);
        let mut args = vec!["demo", "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        run(&args)
    };
    let assets = ["--assets", empty.to_str().unwrap()];
    let out = demo("out", &assets);
    assert!(out.status.success(), "{}", stderr(&out));
    let html = std::fs::read_to_string(d.join("out/report.html")).unwrap();
    assert!(
        html.contains("not installed with"),
        "the missing samples are explained"
    );
    assert!(html.contains("Simulated route") && html.contains("<svg"));

    // The demo reads its sections' parameters: a 1 s limit stops the simulated route early.
    let file = d.join("demo.json");
    let params = ["--params", file.to_str().unwrap()];
    std::fs::write(&file, r#"{"simulate": {"max_time_s": 1.0}}"#).unwrap();
    let out = demo("out2", &[assets, params].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    let html = std::fs::read_to_string(d.join("out2/report.html")).unwrap();
    assert!(html.contains("reached false"), "stopped after 1 s");
    std::fs::write(&file, r#"{"simulate": {"particle": 10}}"#).unwrap();
    let out = demo("out3", &["--params"]);
    assert!(!out.status.success(), "--params needs a file");
    let out = demo("out3", &params);
    assert!(
        !out.status.success() && stderr(&out).contains("simulate.particle"),
        "{}",
        stderr(&out)
    );
}
