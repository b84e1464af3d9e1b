//! Per-episode diagnosis: runs the given episodes with per-step records and, for each
//! collision and intervention, prints the seconds before it (navigator mode, command,
//! executed velocity, the nearest pedestrian in the robot frame with its velocity), so that
//! one can tell who moved into whom and why the robot got stuck.
//!
//! `cargo run --release -p beobot-sim --example diagnose -- WORLD CROWD SEED[,SEED..] [PLOT.svg]`
use beobot_sim::builtin;
use beobot_sim::episode::{EpisodeConfig, run_episode};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("library", String::as_str);
    let crowd = args.get(2).map_or("high", String::as_str);
    let seeds: Vec<u64> = args
        .get(3)
        .map_or("0", String::as_str)
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let world = builtin::world(name).ok_or("no such built-in world")?;
    for seed in seeds {
        let mut cfg = EpisodeConfig::new(&world.routes[0].name, seed, crowd);
        cfg.record_steps = true;
        let ep = run_episode(&world, &cfg)?;
        println!("{}", serde_json::to_string(&ep.summary)?);
        // Time and median lateral deviation per navigator mode.
        let mut by_mode: std::collections::BTreeMap<String, Vec<f32>> = Default::default();
        for s in &ep.steps {
            let key = s.mode.split([' ', '(']).next().unwrap_or("").to_string();
            by_mode.entry(key).or_default().push(s.lateral_m);
        }
        for (m, mut l) in by_mode {
            l.sort_by(f32::total_cmp);
            println!(
                "  mode {m:<16} {:>7.1} s  lateral median {:.2}  p90 {:.2}",
                l.len() as f64 * cfg.dt_s,
                l[l.len() / 2],
                l[l.len() * 9 / 10]
            );
        }
        for (i, s) in ep.steps.iter().enumerate() {
            let bad = s
                .events
                .iter()
                .any(|e| e.starts_with("collision") || e.starts_with("intervention"));
            if !bad {
                continue;
            }
            println!("  t={:.1} {:?}", s.t, s.events);
            // Modes over the last 12 s, run-length coded.
            let from = i.saturating_sub(120);
            let mut runs: Vec<(String, f64, usize)> = Vec::new();
            for r in &ep.steps[from..=i] {
                match runs.last_mut() {
                    Some((m, _, n)) if *m == r.mode => *n += 1,
                    _ => runs.push((r.mode.clone(), r.t, 1)),
                }
            }
            let modes: Vec<String> = runs
                .iter()
                .map(|(m, t, n)| format!("{t:.1}:{m}x{n}"))
                .collect();
            println!("    modes {}", modes.join(" "));
            for r in &ep.steps[i.saturating_sub(15)..=i] {
                let p = r.nearest_pedestrian.map_or_else(String::new, |p| {
                    format!(
                        "ped at ({:+.2},{:+.2}) d={:.2} v=({:+.2},{:+.2})",
                        p[0],
                        p[1],
                        p[0].hypot(p[1]),
                        p[2],
                        p[3]
                    )
                });
                println!(
                    "    {:.1} ({:.1},{:.1},{:.2}) {:<22} cmd ({:+.2},{:+.2}) vel ({:+.2},{:+.2}) lat {:.2} {p}",
                    r.t,
                    r.pose[0],
                    r.pose[1],
                    r.pose[2],
                    r.mode,
                    r.command[0],
                    r.command[1],
                    r.velocity[0],
                    r.velocity[1],
                    r.lateral_m
                );
            }
        }
        if let Some(path) = args.get(4) {
            let path = path.replace("SEED", &seed.to_string());
            std::fs::write(
                &path,
                beobot_sim::plot::trajectory_svg(&world, &ep.trajectory),
            )?;
        }
    }
    Ok(())
}
