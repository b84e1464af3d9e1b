//! A fixed workload for profiling (callgrind, perf): `steps [SECONDS] [CROWD] [SEED] [WORLD]`
//! runs the first SECONDS (default 30: 300 steps) of a built-in world's first route (default
//! the library) and prints the summary and a
//! digest (FNV-1a) of every step record, to compare two builds bit for bit.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut a = std::env::args().skip(1);
    let secs: f64 = a.next().map_or(Ok(30.0), |s| s.parse())?;
    let crowd = a.next().unwrap_or_else(|| "high".into());
    let seed: u64 = a.next().map_or(Ok(1), |s| s.parse())?;
    let name = a.next().unwrap_or_else(|| "library".into());
    let world = beobot_sim::builtin::world(&name).ok_or("no such built-in world")?;
    let mut cfg = beobot_sim::episode::EpisodeConfig::new(&world.routes[0].name, seed, &crowd);
    cfg.max_time_s = Some(secs);
    cfg.record_steps = true;
    let t = std::time::Instant::now();
    let ep = beobot_sim::episode::run_episode(&world, &cfg)?;
    eprintln!("{:.3} s wall", t.elapsed().as_secs_f64());
    let mut digest = 0xcbf2_9ce4_8422_2325u64;
    for s in &ep.steps {
        for b in serde_json::to_string(s)?.bytes() {
            digest = (digest ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    let mut summary = serde_json::to_value(&ep.summary)?;
    summary["wall_s"] = serde_json::Value::Null;
    println!("{summary} steps {} digest {digest:016x}", ep.steps.len());
    Ok(())
}
