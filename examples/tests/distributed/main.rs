//! The nodes over a real Zenoh bus on loopback: every test starts its own router on its own
//! port, runs `beobot node` processes, and kills all of them at the end.
#![cfg(feature = "distributed")]

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU16, Ordering};
use std::time::{Duration, Instant};

use serde_json::Value;

const EXE: &str = env!("CARGO_BIN_EXE_beobot");

static NEXT_PORT: AtomicU16 = AtomicU16::new(0);

fn endpoint() -> String {
    let base = 20_000 + (std::process::id() % 2000) as u16 * 10;
    let n = NEXT_PORT.fetch_add(1, Ordering::SeqCst);
    format!("tcp/127.0.0.1:{}", base + n)
}

/// Children killed when the test ends, however it ends.
struct Nodes(Vec<Child>);

impl Drop for Nodes {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Nodes {
    fn start(&mut self, args: &[&str]) -> usize {
        let child = Command::new(EXE)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start node");
        self.0.push(child);
        self.0.len() - 1
    }

    /// Starts a node whose standard output and error go to `stdout` and `stderr` (files,
    /// for long outputs that would fill a pipe nobody reads until the end).
    fn start_to(&mut self, args: &[&str], stdout: Stdio, stderr: Stdio) -> usize {
        let child = Command::new(EXE)
            .args(args)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(stderr)
            .spawn()
            .expect("start node");
        self.0.push(child);
        self.0.len() - 1
    }

    /// Starts `beobot node ROLE --connect EP --robot t EXTRA…`.
    fn node(&mut self, role: &str, ep: &str, extra: &[&str]) -> usize {
        let mut args = vec!["node", role, "--connect", ep, "--robot", "t"];
        args.extend_from_slice(extra);
        self.start(&args)
    }

    fn router(ep: &str) -> Self {
        let mut n = Nodes(Vec::new());
        n.start(&["node", "router", "--listen", ep, "--robot", "t"]);
        std::thread::sleep(Duration::from_millis(1000));
        n
    }

    /// Waits for node `i` to exit within `limit`, returning its output.
    fn finish(&mut self, i: usize, limit: Duration) -> Output {
        let start = Instant::now();
        loop {
            if let Ok(Some(_)) = self.0[i].try_wait() {
                break;
            }
            assert!(
                start.elapsed() < limit,
                "node {i} still running after {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        let child = std::mem::replace(
            &mut self.0[i],
            Command::new("true").spawn().expect("placeholder"),
        );
        child.wait_with_output().expect("output")
    }
}

fn lines(out: &Output) -> Vec<Value> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

fn db_args(entries: &str) -> Vec<&str> {
    vec!["--entries", entries, "--seed", "3", "--shards", "3"]
}

/// A Zenoh client session of the test itself on the router at `ep`.
fn client_session(ep: &str) -> zenoh::Session {
    use zenoh::Wait;
    let mut config = zenoh::Config::default();
    config.insert_json5("mode", "\"client\"").unwrap();
    config
        .insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    config
        .insert_json5("connect/endpoints", &format!("[\"{ep}\"]"))
        .unwrap();
    zenoh::open(config).wait().unwrap()
}

mod sim;

#[test]
fn ping_pong_round_trip_over_the_router() {
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    nodes.node("pong", &ep, &[]);
    std::thread::sleep(Duration::from_millis(300));
    let ping = nodes.node(
        "ping",
        &ep,
        &["--payload", "scan", "--count", "30", "--rate", "200"],
    );
    let out = nodes.finish(ping, Duration::from_secs(20));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = &lines(&out)[0]["summary"];
    assert_eq!(s["lost"], 0, "{s}");
    assert!(s["rtt_p50_ms"].as_f64().unwrap() < 50.0, "{s}");
}

#[test]
fn distributed_search_equals_the_local_search() {
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    for k in ["2", "0", "1"] {
        let mut a = vec!["--serve", k];
        a.extend(db_args("20000"));
        nodes.node("landmarks", &ep, &a);
    }
    std::thread::sleep(Duration::from_millis(500));
    let mut a = vec!["--searches", "6", "--block", "512"];
    a.extend(db_args("20000"));
    let s = nodes.node("search", &ep, &a);
    let out = nodes.finish(s, Duration::from_secs(60));
    let recs = lines(&out);
    assert!(
        out.status.success(),
        "{recs:?} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = &recs.last().unwrap()["summary"];
    assert_eq!(summary["equal_to_local"], 6, "{summary}");
    assert_eq!(summary["failed"], 0);
    // The searches found the two planted landmarks at least once.
    assert!(recs.iter().any(|r| r["matches"].as_u64() >= Some(2)));
}

#[test]
fn a_worker_killed_mid_run_is_replaced_or_reported() {
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    // Shard 2 is served twice (workers b and c); shard 1 only by b.
    let mut workers = Vec::new();
    for serve in ["0", "1,2", "2"] {
        let mut a = vec!["--serve", serve, "--work-us", "20"];
        a.extend(db_args("6000"));
        workers.push(nodes.node("landmarks", &ep, &a));
    }
    std::thread::sleep(Duration::from_millis(500));
    let mut a = vec![
        "--searches",
        "40",
        "--block",
        "256",
        "--timeout-ms",
        "1500",
        "--work-us",
        "20",
    ];
    a.extend(db_args("6000"));
    let s = nodes.node("search", &ep, &a);
    std::thread::sleep(Duration::from_millis(1500));
    // Kill worker b: shard 2 is still served by c, shard 1 by nobody.
    let b = workers[1];
    let _ = nodes.0[b].kill();
    let out = nodes.finish(s, Duration::from_secs(90));
    let recs = lines(&out);
    // Every search either equals the local answer or fails naming the missing shard.
    let mut failed = 0;
    for r in &recs[..recs.len() - 1] {
        if let Some(e) = r["error"].as_str() {
            failed += 1;
            assert!(e.contains("shard 1"), "{e}");
        } else {
            assert_eq!(r["equal_to_local"], true, "{r}");
        }
    }
    assert!(failed > 0, "the kill came after the last search: {recs:?}");
    assert!(!out.status.success());
}

/// The localizer searches the front end's regions over the landmark workers, in the
/// priority order of its estimate; when the only worker of a shard dies, each later search
/// reports the shard missing and the localizer goes on publishing poses.
#[test]
fn the_localizer_searches_the_frontends_regions_over_the_workers() {
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    let mut workers = Vec::new();
    for serve in ["0", "1", "2"] {
        let mut a = vec!["--serve", serve];
        a.extend(db_args("3000"));
        workers.push(nodes.node("landmarks", &ep, &a));
    }
    let loc = nodes.node(
        "localizer",
        &ep,
        &[
            "--landmark-shards",
            "3",
            "--db-entries",
            "3000",
            "--db-seed",
            "3",
            "--landmark-timeout-ms",
            "300",
            "--count",
            "100",
        ],
    );
    nodes.node("frontend", &ep, &[]);
    std::thread::sleep(Duration::from_millis(1000));
    let log = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/laser/intel-corrected.log.gz"
    );
    let frames = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/frames");
    nodes.node(
        "sim",
        &ep,
        &["--log", log, "--rate", "20", "--count", "400"],
    );
    nodes.node(
        "camera",
        &ep,
        &["--frames", frames, "--rate", "5", "--loop", "--count", "40"],
    );
    std::thread::sleep(Duration::from_millis(2500));
    let _ = nodes.0[workers[2]].kill();
    let out = nodes.finish(loc, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let recs = lines(&out);
    let searches: Vec<&Value> = recs
        .iter()
        .filter(|r| r.get("landmark_search").is_some())
        .collect();
    let answered: Vec<&&Value> = searches.iter().filter(|r| r["error"].is_null()).collect();
    assert!(!answered.is_empty(), "{recs:?}");
    for r in &answered {
        assert_eq!(r["queue_len"], 3000, "{r}");
        assert!(r["processed"].as_u64().unwrap() <= 3000, "{r}");
    }
    let missing = searches.iter().filter(|r| !r["error"].is_null()).count();
    assert!(missing > 0, "the kill came after the last search: {recs:?}");
    for r in searches.iter().filter(|r| !r["error"].is_null()) {
        assert!(r["error"].as_str().unwrap().contains("shard 2"), "{r}");
    }
    // Poses went on after the searches failed.
    assert_eq!(
        recs.iter().filter(|r| r.get("odometry").is_some()).count(),
        100
    );
}

#[test]
fn a_restarted_camera_rejoins_and_versions_are_checked() {
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    let frames = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/frames");
    // The frontend must be subscribed before the first camera publishes (frames are not
    // replayed): the sleeps leave room for a loaded machine, and each camera sends one frame
    // more than the frontend needs from it, so a frame lost while the bus routes a new
    // publisher (other tests' nodes load the 2 cores) does not fail the test; 4 frames need
    // the restarted camera's.
    let fe = nodes.node("frontend", &ep, &["--count", "4"]);
    std::thread::sleep(Duration::from_millis(2000));
    for _ in 0..2 {
        let cam = nodes.node(
            "camera",
            &ep,
            &["--frames", frames, "--count", "3", "--rate", "5"],
        );
        let out = nodes.finish(cam, Duration::from_secs(20));
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = nodes.finish(fe, Duration::from_secs(30));
    let recs = lines(&out);
    assert_eq!(recs.len(), 4, "{recs:?}");
    assert!(recs.iter().all(|r| r["regions"].as_u64() > Some(0)));

    // A frame of another wire version is refused with a message naming both versions.
    let fe = nodes.node("frontend", &ep, &["--count", "1"]);
    std::thread::sleep(Duration::from_millis(2000));
    {
        use zenoh::Wait;
        let session = client_session(&ep);
        // The envelope of wire version 99 (kind 1, an image), as a newer beobot would send.
        let mut payload = b"BEOB".to_vec();
        payload.extend(99u16.to_le_bytes());
        payload.extend([1, 0, 0, 0, 0]);
        session
            .put("beobot/t/camera/frame", payload)
            .wait()
            .unwrap();
        std::thread::sleep(Duration::from_millis(300));
        session.close().wait().unwrap();
    }
    let _ = nodes.0[fe].kill();
    let out = nodes.finish(fe, Duration::from_secs(5));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("wire version 99") && err.contains("different beobot versions"),
        "{err}"
    );
}

#[test]
fn launch_runs_a_chain_and_stops_it() {
    let ep = endpoint();
    let frames = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/frames");
    let desc = format!(
        r#"{{"robot": "l", "router": {{"listen": "{ep}"}},
            "nodes": [
              {{"name": "fe", "role": "frontend", "args": ["--count", "3"], "params": "fe.json"}},
              {{"name": "road", "role": "road", "args": ["--count", "3"]}},
              {{"name": "cam", "role": "camera", "args": ["--frames", "{frames}", "--rate", "8", "--count", "16", "--loop"]}}
            ]}}"#
    );
    let dir = std::env::temp_dir().join(format!("beobot-launch-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("launch.json");
    std::fs::write(&path, desc).unwrap();
    // The front end's params file sits next to the description and names it relatively.
    std::fs::write(
        dir.join("fe.json"),
        r#"{"front_end_width": 128, "front_end_height": 96}"#,
    )
    .unwrap();
    let mut child = Command::new(EXE)
        .args(["launch", path.to_str().unwrap(), "--seconds", "30"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let reader = BufReader::new(child.stdout.take().unwrap());
    let recs: Vec<Value> = reader
        .lines()
        .map_while(Result::ok)
        .filter_map(|l| serde_json::from_str(&l).ok())
        .collect();
    let status = child.wait().unwrap();
    // Every node finished by its count, so the launcher stopped the router and succeeded.
    assert!(status.success());
    let count = |node: &str| recs.iter().filter(|r| r["node"] == node).count();
    assert_eq!(count("frontend"), 3, "{recs:?}");
    assert_eq!(count("road"), 3, "{recs:?}");
}

#[test]
fn node_params_files_are_read_and_checked_before_joining_the_bus() {
    let dir = std::env::temp_dir().join(format!("beobot-node-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    // No router runs: a bad file must be refused before the node waits for the bus.
    let counted: &[&str] = &["--count", "1"];
    let worker: &[&str] = &["--entries", "10", "--shards", "1", "--serve", "0"];
    let searcher: &[&str] = &["--entries", "10", "--shards", "1", "--searches", "1"];
    for (role, extra, text, field) in [
        (
            "frontend",
            counted,
            r#"{"front_end": {"atention": {}}}"#,
            "front_end.atention",
        ),
        (
            "road",
            counted,
            r#"{"camera": {"hfov": 70}}"#,
            "camera.hfov",
        ),
        (
            "localizer",
            counted,
            r#"{"mcl": {"particle": 10}}"#,
            "mcl.particle",
        ),
        (
            "navigator",
            counted,
            r#"{"grid": {"cell": 1}}"#,
            "grid.cell",
        ),
        ("landmarks", worker, r#"{"max_match": 2}"#, "max_match"),
        ("search", searcher, r#"{"after_on": 0.2}"#, "after_on"),
        ("motor", counted, r#"{"wheel_base": 0.5}"#, "wheel_base"),
        // A known field with a bad value is refused too, by name.
        ("search", searcher, r#"{"after_one": 2.0}"#, "after_one"),
        ("motor", counted, r#"{"address": 12}"#, "address"),
    ] {
        std::fs::write(&bad, text).unwrap();
        let out = Command::new(EXE)
            .args(["node", role, "--robot", "t"])
            .args(extra)
            .arg("--params")
            .arg(&bad)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains(field),
            "{role}: {err}"
        );
    }
    for (role, field) in [
        ("search", "after_none"),
        ("landmarks", "max_matches"),
        ("motor", "max_speed_mps"),
        ("saliency-worker", "map_level"),
    ] {
        let out = Command::new(EXE)
            .args(["params", "node", "--role", role])
            .output()
            .unwrap();
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert!(v[field].is_number(), "{role}: {v}");
    }
    let out = Command::new(EXE)
        .args(["params", "node", "--role", "navigator"])
        .output()
        .unwrap();
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["grid"].is_object() && v["plan"].is_object(), "{v}");
}

/// Distributed saliency (Table 2.9): three workers share the seven sub-channels of a real
/// 320x240 frame; the master's combined map equals the single-process one bit for bit.
#[test]
fn distributed_saliency_equals_the_single_process_map() {
    let ep = endpoint();
    let mut nodes = Nodes::router(&ep);
    for (k, channels) in ["0,3,6", "1,4", "2,5"].iter().enumerate() {
        let name = format!("w{k}");
        nodes.node(
            "saliency-worker",
            &ep,
            &["--channels", channels, "--name", &name],
        );
    }
    let frame = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/road/camvid/0001TP_008550.jpg"
    );
    let master = nodes.node(
        "saliency",
        &ep,
        &["--frames", frame, "--repeat", "3", "--timeout-ms", "20000"],
    );
    let out = nodes.finish(master, Duration::from_secs(60));
    let recs = lines(&out);
    assert!(
        out.status.success(),
        "{recs:?} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let frames: Vec<&Value> = recs.iter().filter(|r| r.get("frame").is_some()).collect();
    assert_eq!(frames.len(), 3, "{recs:?}");
    for f in frames {
        assert_eq!(f["equal_to_local"], true, "{f}");
        assert_eq!(f["workers"].as_object().map(|w| w.len()), Some(3), "{f}");
    }
}
