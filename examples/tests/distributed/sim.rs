//! The closed loop with beobot-sim over the bus: lockstep (abstract sensors and camera
//! mode), a planner on `cmd_vel`, the navigator on the robot's own topics, and a sim without
//! a robot.

use std::process::Stdio;
use std::time::Duration;

use serde_json::Value;

use super::{Nodes, endpoint, lines};

/// The closed loop over the bus: a `sim` node running the short world against a `localizer`
/// and a `navigator` node, in lockstep, reaches the goal with every step's record equal to
/// the in-process episode's.
#[test]
fn the_closed_loop_over_the_bus_is_the_in_process_episode() {
    use beobot_sim::episode::{EpisodeConfig, run_episode};
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    let episode = ["--builtin", "short", "--route", "short", "--seed", "1"];
    let robot = |role| {
        let mut a = vec!["node", role, "--connect", &ep, "--robot", "t"];
        a.extend(episode);
        a
    };
    let dir = std::env::temp_dir().join(format!("beobot-closed-loop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = |name: &str| Stdio::from(std::fs::File::create(dir.join(name)).unwrap());
    nodes.start_to(&robot("localizer"), Stdio::null(), file("localizer.err"));
    nodes.start_to(&robot("navigator"), Stdio::null(), file("navigator.err"));
    let records = dir.join("sim.jsonl");
    let mut sim_args = robot("sim");
    sim_args.extend(["--timeout-ms", "20000"]);
    let sim = nodes.start_to(&sim_args, file("sim.jsonl"), file("sim.err"));
    let out = nodes.finish(sim, Duration::from_secs(120));
    let err = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap_or_default();
    assert!(
        out.status.success(),
        "sim failed: {:?}\nsim: {}\nlocalizer: {}\nnavigator: {}",
        out.status,
        err("sim.err"),
        err("localizer.err"),
        err("navigator.err")
    );
    let text = std::fs::read_to_string(&records).unwrap();
    let mut config = EpisodeConfig::new("short", 1, "low");
    config.record_steps = true;
    let want = run_episode(&beobot_sim::builtin::short_world(), &config).unwrap();
    assert!(want.summary.reached);
    let steps: Vec<&str> = text.lines().filter(|l| l.contains("\"record\"")).collect();
    assert_eq!(steps.len(), want.steps.len());
    for (k, (line, rec)) in steps.iter().zip(&want.steps).enumerate() {
        // Compared as text: the exact floats, not what parsing them back would round to.
        let expected = serde_json::json!({"node": "sim", "step": k + 1, "record": rec});
        assert_eq!(*line, expected.to_string(), "step {}", k + 1);
    }
    let summary: Value = text
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .find(|v| v.get("summary").is_some())
        .expect("summary line");
    assert_eq!(summary["summary"]["reached"], true, "{summary}");
    assert_eq!(
        summary["summary"]["distance_m"].as_f64(),
        Some(want.summary.distance_m)
    );
}

/// Camera mode over the bus: the sim renders the view and runs the road recognizer on it,
/// and the first 3 simulated seconds are the in-process camera-mode episode's, step for step.
#[test]
fn the_closed_loop_in_camera_mode_is_the_in_process_episode() {
    use beobot_sim::camera::RenderParams;
    use beobot_sim::episode::{EpisodeConfig, run_episode};
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    let dir = std::env::temp_dir().join(format!("beobot-camera-loop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let params = dir.join("episode.json");
    std::fs::write(&params, r#"{"max_time_s": 3.0}"#).unwrap();
    let params_arg = params.to_str().unwrap().to_string();
    let episode = [
        "--builtin",
        "short",
        "--seed",
        "2",
        "--camera",
        "--episode-params",
        &params_arg,
    ];
    for role in ["localizer", "navigator"] {
        let mut a = vec!["node", role, "--connect", &ep, "--robot", "t"];
        a.extend(episode);
        nodes.start_to(&a, Stdio::null(), Stdio::null());
    }
    let mut a = vec!["node", "sim", "--connect", &ep, "--robot", "t"];
    a.extend(episode);
    a.extend(["--timeout-ms", "20000"]);
    let sim = nodes.start(&a);
    let out = nodes.finish(sim, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut config = EpisodeConfig::new("short", 2, "low");
    config.record_steps = true;
    config.max_time_s = Some(3.0);
    config.camera = Some(RenderParams::default());
    let want = run_episode(&beobot_sim::builtin::short_world(), &config).unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let steps: Vec<&str> = text.lines().filter(|l| l.contains("\"record\"")).collect();
    assert_eq!(steps.len(), want.steps.len());
    assert!(want.steps.len() >= 29, "{}", want.steps.len());
    for (k, (line, rec)) in steps.iter().zip(&want.steps).enumerate() {
        let expected = serde_json::json!({"node": "sim", "step": k + 1, "record": rec});
        assert_eq!(*line, expected.to_string(), "step {}", k + 1);
    }
}

/// The navigator node on the robot's own topics (no simulator): a CARMEN log replayed as
/// `scan` and `odometry`, the localizer's `pose`, and the chapter-5 navigator on the
/// synthetic loop stepping on them and publishing `cmd_vel` within the motor caps.
#[test]
fn the_navigator_node_drives_on_real_topics() {
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    let log = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/laser/intel-corrected.log.gz"
    );
    let nav = nodes.node("navigator", &ep, &["--count", "10"]);
    nodes.node("localizer", &ep, &[]);
    std::thread::sleep(Duration::from_millis(1500));
    nodes.node(
        "sim",
        &ep,
        &["--log", log, "--rate", "20", "--count", "200"],
    );
    let out = nodes.finish(nav, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let recs = lines(&out);
    assert_eq!(recs.len(), 10, "{recs:?}");
    for r in &recs {
        let (v, w) = (r["v_mps"].as_f64().unwrap(), r["w_radps"].as_f64().unwrap());
        // Within the default motor caps (0.33 of top speed forward, 0.98 rad/s turning).
        assert!(v.abs() <= 1.0 && w.abs() <= 1.0, "{r}");
        assert!(!r["mode"].is_null() && r["leg"].as_u64() == Some(0), "{r}");
    }
    assert!(recs.iter().any(|r| r["trigger"] == "scan"), "{recs:?}");
}

/// A planner that knows only the ROS-shaped topics drives the sim's world: the sim
/// (`--drive cmd-vel --ground-truth`, five times real time) publishes `scan`, `odometry`,
/// `road` and the true `pose` and applies the newest `cmd_vel`; our navigator node on those
/// topics takes the short route to its goal.
#[test]
fn a_planner_on_cmd_vel_drives_the_sim_to_the_goal() {
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    let episode = [
        "--builtin",
        "short",
        "--route",
        "short",
        "--seed",
        "1",
        "--drive",
        "cmd-vel",
    ];
    let dir = std::env::temp_dir().join(format!("beobot-cmd-vel-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = |name: &str| Stdio::from(std::fs::File::create(dir.join(name)).unwrap());
    let mut nav_args = vec!["node", "navigator", "--connect", &ep, "--robot", "t"];
    nav_args.extend(episode);
    nodes.start_to(&nav_args, Stdio::null(), file("navigator.err"));
    // The motor node writes the BeoPilot frames of the first 20 commands.
    let frames = dir.join("motor.bin");
    let frames_arg = frames.to_str().unwrap().to_string();
    let _ = std::fs::remove_file(&frames);
    let motor = nodes.node("motor", &ep, &["--count", "20", "--out", &frames_arg]);
    let mut sim_args = vec!["node", "sim", "--connect", &ep, "--robot", "t"];
    sim_args.extend(episode);
    sim_args.extend(["--ground-truth", "--rate", "50", "--timeout-ms", "20000"]);
    let sim = nodes.start_to(&sim_args, file("sim.jsonl"), file("sim.err"));
    let out = nodes.finish(sim, Duration::from_secs(120));
    let err = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap_or_default();
    assert!(
        out.status.success(),
        "sim failed: {:?}\nsim: {}\nnavigator: {}",
        out.status,
        err("sim.err"),
        err("navigator.err")
    );
    let text = std::fs::read_to_string(dir.join("sim.jsonl")).unwrap();
    let summary: Value = text
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .find(|v| v.get("summary").is_some())
        .expect("summary line");
    let s = &summary["summary"];
    assert_eq!(s["reached"], true, "{summary}");
    assert_eq!(s["collisions"], 0, "{summary}");
    assert!(s["loc_error_median_m"].is_null(), "{summary}");
    assert!(s["lateral_median_m"].as_f64().unwrap() < 0.5, "{summary}");
    let steps = text.lines().filter(|l| l.contains("\"record\"")).count() as u64;
    // Nearly every step had a fresh command.
    assert!(
        summary["cmd_vel_received"].as_u64().unwrap() * 10 >= steps * 9,
        "{summary}"
    );
    let m = nodes.finish(motor, Duration::from_secs(10));
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    let bytes = std::fs::read(&frames).unwrap();
    assert_eq!(bytes.len(), 20 * 4);
    for f in bytes.chunks(4) {
        assert_eq!((f[0], f[2]), (101, 100), "{f:?}");
    }
    // The robot drove forward.
    assert!(bytes.chunks(4).any(|f| (f[1] as i8) > 0), "{bytes:?}");
}

#[test]
fn a_sim_without_a_robot_fails_clearly() {
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    // In lockstep the silent node is the localizer; driven by `cmd_vel`, no planner.
    let lockstep: &[&str] = &["--retry-ms", "300"];
    let cmd_vel: &[&str] = &["--drive", "cmd-vel"];
    for (extra, needles) in [
        (lockstep, &["localizer", "step 1"][..]),
        (cmd_vel, &["no cmd_vel within 1500 ms"][..]),
    ] {
        let mut args = vec!["--builtin", "short", "--timeout-ms", "1500"];
        args.extend_from_slice(extra);
        let sim = nodes.node("sim", &ep, &args);
        let out = nodes.finish(sim, Duration::from_secs(30));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{err}");
        for n in needles {
            assert!(err.contains(n), "{n:?} in {err}");
        }
    }
}
