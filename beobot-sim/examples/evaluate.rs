//! The full evaluation: every built-in route × seeds × both crowd levels, and the
//! nearness-diagram test, printed as JSON lines with a summary. Slow (minutes), so it is an
//! example rather than a test:
//!
//! `cargo run --release -p beobot-sim --example evaluate -- [routes|nd|all] [seeds] [crowd]`
use beobot_sim::builtin;
use beobot_sim::episode::EpisodeConfig;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map_or("all", String::as_str);
    let seeds: u64 = args.get(2).map_or(Ok(10), |s| s.parse())?;
    let crowds: Vec<&str> = match args.get(3).map(String::as_str) {
        Some("low") => vec!["low"],
        Some("high") => vec!["high"],
        _ => vec!["low", "high"],
    };
    let only: Option<&str> = args.get(4).map(String::as_str);
    if what == "routes" || what == "all" {
        for name in builtin::names() {
            if only.is_some_and(|o| o != name) {
                continue;
            }
            let world = builtin::world(name).ok_or("built-in world")?;
            for crowd in &crowds {
                let configs: Vec<EpisodeConfig> = (0..seeds)
                    .map(|s| EpisodeConfig::new(&world.routes[0].name, s, crowd))
                    .collect();
                let eps = beobot_sim::run_episodes(&world, &configs)?;
                let mut loc = Vec::new();
                let mut lat = Vec::new();
                for e in &eps {
                    println!("{}", serde_json::to_string(&e.summary)?);
                    loc.push(e.summary.loc_error_median_m.unwrap_or(f64::NAN));
                    lat.push(e.summary.lateral_median_m.unwrap_or(f64::NAN));
                }
                loc.sort_by(f64::total_cmp);
                lat.sort_by(f64::total_cmp);
                let reached = eps.iter().filter(|e| e.summary.reached).count();
                let coll: u32 = eps.iter().map(|e| e.summary.collisions).sum();
                let maxi = eps
                    .iter()
                    .map(|e| e.summary.interventions)
                    .max()
                    .unwrap_or(0);
                println!(
                    "{{\"group\":\"{name}/{crowd}\",\"reached\":{reached},\"episodes\":{},\"collisions\":{coll},\"max_interventions\":{maxi},\"median_of_loc_medians\":{:.3},\"median_of_lateral_medians\":{:.3}}}",
                    eps.len(),
                    loc[loc.len() / 2],
                    lat[lat.len() / 2]
                );
            }
        }
    }
    if what == "nd" || what == "all" {
        let runs = beobot_sim::nd_test::run_all()?;
        for r in &runs {
            println!("{}", serde_json::to_string(r)?);
        }
        let ok = runs.iter().filter(|r| r.success).count();
        let coll: u32 = runs.iter().map(|r| r.collisions).sum();
        println!(
            "{{\"summary\":{{\"runs\":{},\"success\":{ok},\"collisions\":{coll}}}}}",
            runs.len()
        );
    }
    Ok(())
}
