//! Drives the short test world once and prints its summary and the last steps.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args().nth(1).map_or(Ok(1), |s| s.parse())?;
    let world = std::env::args()
        .nth(2)
        .map_or_else(
            || Some(beobot_sim::builtin::short_world()),
            |n| beobot_sim::builtin::world(&n),
        )
        .ok_or("no such world")?;
    let crowd = std::env::args().nth(3).unwrap_or_else(|| "low".into());
    let mut cfg = beobot_sim::episode::EpisodeConfig::new(&world.routes[0].name, seed, &crowd);
    cfg.record_steps = true;
    let ep = beobot_sim::episode::run_episode(&world, &cfg)?;
    for s in ep
        .steps
        .iter()
        .filter(|s| !s.events.is_empty() && !s.events.iter().all(|e| e == "landmark"))
    {
        println!("{}", serde_json::to_string(s)?);
    }
    let every = (ep.steps.len() / 40).max(1);
    for s in ep.steps.iter().step_by(every) {
        println!(
            "{:.1} pose {:?} est {:?} err {:.2} lat {:.2} cmd {:?} {}",
            s.t, s.pose, s.estimate, s.loc_error_m, s.lateral_m, s.command, s.mode
        );
    }
    println!("{}", serde_json::to_string(&ep.summary)?);
    std::fs::write(
        "/tmp/sim_traj.svg",
        beobot_sim::plot::trajectory_svg(&world, &ep.trajectory),
    )?;
    Ok(())
}
