//! `run_episode` against per-step records written before the episode runner was split into
//! the world and robot steppers: the loop over the two must give the very same episodes.
//!
//! `BEOBOT_WRITE_GOLDEN=1 cargo test -p beobot-sim --test episode_golden` rewrites the file
//! (only ever on purpose, when the simulation is meant to change).

use beobot_sim::builtin;
use beobot_sim::episode::{EpisodeConfig, run_episode};

const GOLDEN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../testdata/sim/episode_golden.txt"
);

fn configs() -> Vec<EpisodeConfig> {
    let mut low = EpisodeConfig::new("short", 1, "low");
    low.record_steps = true;
    // A dense crowd: pedestrians near the robot, the crowd model in every step.
    let mut high = EpisodeConfig::new("short", 5, "high");
    high.record_steps = true;
    high.max_time_s = Some(40.0);
    // A robot too slow to make 0.5 m in 10 s: stuck interventions, each resetting the
    // navigator.
    let mut slow = EpisodeConfig::new("short", 2, "low");
    slow.record_steps = true;
    slow.max_time_s = Some(35.0);
    slow.navigator.caps.trans_cap = 0.02;
    let out = vec![low, high, slow];
    #[cfg(feature = "camera")]
    let out = {
        let mut out = out;
        let mut camera = EpisodeConfig::new("short", 0, "low");
        camera.record_steps = true;
        camera.max_time_s = Some(15.0);
        camera.camera = Some(beobot_sim::camera::RenderParams::default());
        out.push(camera);
        out
    };
    out
}

/// An episode as text lines: its summary, each step record and its trajectory. Compared as
/// text, since the shortest round-trip float printing is exact where parsing JSON back
/// would round.
fn episode_lines(c: &EpisodeConfig) -> Vec<String> {
    let w = builtin::short_world();
    let ep = run_episode(&w, c).unwrap();
    let mut summary = serde_json::to_value(&ep.summary).unwrap();
    // The one field that is not a function of the configuration.
    summary.as_object_mut().unwrap().remove("wall_s");
    let mut out = vec![summary.to_string()];
    out.extend(ep.steps.iter().map(|s| serde_json::to_string(s).unwrap()));
    out.push(serde_json::to_string(&ep.trajectory).unwrap());
    out
}

#[test]
fn episodes_equal_the_records_made_before_the_split() {
    let got: Vec<Vec<String>> = configs().iter().map(episode_lines).collect();
    let text: String = got
        .iter()
        .enumerate()
        .flat_map(|(i, lines)| lines.iter().map(move |l| format!("{i} {l}\n")))
        .collect();
    if std::env::var_os("BEOBOT_WRITE_GOLDEN").is_some() {
        std::fs::write(GOLDEN, text).unwrap();
        return;
    }
    // Without the camera feature the camera episode (the last) is not run.
    let want: String = std::fs::read_to_string(GOLDEN)
        .unwrap()
        .lines()
        .filter(|l| {
            l.split_once(' ')
                .and_then(|(i, _)| i.parse::<usize>().ok())
                .is_some_and(|i| i < got.len())
        })
        .map(|l| format!("{l}\n"))
        .collect();
    for (k, (a, b)) in text.lines().zip(want.lines()).enumerate() {
        // The first line that differs, with its episode number and step.
        assert_eq!(a, b, "line {k}");
    }
    assert_eq!(text.lines().count(), want.lines().count());
    // The records cover what the split must keep: interventions and their resets.
    let slow: serde_json::Value = serde_json::from_str(&got[2][0]).unwrap();
    assert!(slow["interventions"].as_u64().unwrap() >= 2, "{slow}");
}

/// The localizer and the navigator in two `RobotStepper`s (as in two processes), each
/// seeing only the frames and answers: the same episode as `run_episode`.
#[test]
fn the_robot_halves_in_two_steppers_give_the_same_episode() {
    use beobot_sim::episode::{RobotStepper, StepOutcome, WorldStepper};
    let w = builtin::short_world();
    for c in &configs()[1..3] {
        let want = run_episode(&w, c).unwrap();
        let mut sim = WorldStepper::new(&w, c).unwrap();
        let mut localizer = RobotStepper::new(&w, c).unwrap();
        let mut navigator = RobotStepper::new(&w, c).unwrap();
        while let Some(frame) = sim.sense().unwrap() {
            let loc = localizer.localize(&frame).unwrap();
            let road = sim.observe_road(&loc).unwrap();
            let cmd = navigator.navigate(&frame, &loc, &road).unwrap();
            if sim.apply(&cmd).unwrap() == StepOutcome::Arrived {
                break;
            }
        }
        let got = sim.finish();
        assert_eq!(got.steps, want.steps);
        assert_eq!(got.trajectory, want.trajectory);
    }
}

#[test]
fn steps_out_of_order_are_errors() {
    use beobot_sim::episode::{RobotStepper, WorldStepper};
    let w = builtin::short_world();
    let c = EpisodeConfig::new("short", 1, "low");
    let mut sim = WorldStepper::new(&w, &c).unwrap();
    let mut robot = RobotStepper::new(&w, &c).unwrap();
    let frame = sim.sense().unwrap().unwrap();
    assert!(sim.sense().is_err(), "a second frame before the road");
    let loc = robot.localize(&frame).unwrap();
    let road = sim.observe_road(&loc).unwrap();
    let mut cmd = robot.navigate(&frame, &loc, &road).unwrap();
    cmd.step += 1;
    assert!(sim.apply(&cmd).is_err(), "a command of another step");
}
