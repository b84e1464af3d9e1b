//! Drives a route in camera mode and prints its summary and the camera's drop-out share
//! (`cargo run --release -p beobot-sim --example camera_short -- [world] [seed] [crowd]`;
//! the short test world by default; `LATERAL_GAIN=g` overrides the navigator's lateral gain).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let world = std::env::args()
        .nth(1)
        .map_or_else(
            || Some(beobot_sim::builtin::short_world()),
            |n| beobot_sim::builtin::world(&n),
        )
        .ok_or("no such world")?;
    let seed: u64 = std::env::args().nth(2).map_or(Ok(0), |s| s.parse())?;
    let crowd = std::env::args().nth(3).unwrap_or_else(|| "low".into());
    let mut cfg = beobot_sim::episode::EpisodeConfig::new(&world.routes[0].name, seed, &crowd);
    cfg.record_steps = true;
    cfg.camera = Some(beobot_sim::camera::RenderParams::default());
    if let Ok(g) = std::env::var("LATERAL_GAIN") {
        cfg.navigator.lateral_gain = g.parse()?;
    }
    let ep = beobot_sim::episode::run_episode(&world, &cfg)?;
    let drops = ep
        .steps
        .iter()
        .filter(|s| s.events.iter().any(|e| e == "camera:no_road"))
        .count();
    if let Ok(path) = std::env::var("POSES_OUT") {
        let text: String = ep
            .steps
            .iter()
            .map(|s| format!("{},{},{}\n", s.pose[0], s.pose[1], s.pose[2]))
            .collect();
        std::fs::write(path, text)?;
    }
    // STEPS_OUT: every step record as a JSON line; WORLD_OUT: the world as JSON.
    if let Ok(path) = std::env::var("STEPS_OUT") {
        let mut text = String::new();
        for s in &ep.steps {
            text.push_str(&serde_json::to_string(s)?);
            text.push('\n');
        }
        std::fs::write(path, text)?;
    }
    if let Ok(path) = std::env::var("WORLD_OUT") {
        std::fs::write(path, serde_json::to_string(&world)?)?;
    }
    let every = (ep.steps.len() / 30).max(1);
    for s in ep.steps.iter().step_by(every) {
        println!(
            "{:.1} pose {:?} lat {:.2} cmd {:?} {} {:?}",
            s.t, s.pose, s.lateral_m, s.command, s.mode, s.events
        );
    }
    // DUMP=t0,t1 prints every step in that window.
    if let Ok(w) = std::env::var("DUMP") {
        let v: Vec<f64> = w.split(',').map(str::parse).collect::<Result<_, _>>()?;
        for s in ep.steps.iter().filter(|s| s.t >= v[0] && s.t <= v[1]) {
            println!(
                "{:.1} pose {:?} lat {:.2} cmd {:?} {} {:?}",
                s.t, s.pose, s.lateral_m, s.command, s.mode, s.events
            );
        }
    }
    for s in ep
        .steps
        .iter()
        .filter(|s| s.events.iter().any(|e| e.starts_with("interv")))
    {
        println!("{}", serde_json::to_string(s)?);
    }
    println!(
        "no-road frames {drops} of {} ({:.1} %)",
        ep.steps.len(),
        100.0 * drops as f64 / ep.steps.len().max(1) as f64
    );
    println!("{}", serde_json::to_string(&ep.summary)?);
    Ok(())
}
