//! Prints the per-step records of one episode between two times (debugging aid):
//! `window SEED WORLD CROWD T0 T1`.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    let seed: u64 = a[1].parse()?;
    let world = beobot_sim::builtin::world(&a[2]).ok_or("no such world")?;
    let (t0, t1): (f64, f64) = (a[4].parse()?, a[5].parse()?);
    let mut cfg = beobot_sim::episode::EpisodeConfig::new(&world.routes[0].name, seed, &a[3]);
    cfg.record_steps = true;
    let ep = beobot_sim::episode::run_episode(&world, &cfg)?;
    for s in ep.steps.iter().filter(|s| s.t >= t0 && s.t <= t1) {
        println!(
            "{:.1} pose {:.2?} est {:.2?} lat {:.2} cmd {:.2?} {} {:?}",
            s.t, s.pose, s.estimate, s.lateral_m, s.command, s.mode, s.events
        );
    }
    println!("{}", serde_json::to_string(&ep.summary)?);
    Ok(())
}
