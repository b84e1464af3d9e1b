//! `beobot launch FILE`: starts the nodes a launch description lists as separate processes.
//!
//! The description (JSON):
//!
//! ```json
//! {
//!   "robot": "beobot",
//!   "router": { "listen": "tcp/127.0.0.1:7447", "host": "local" },
//!   "nodes": [
//!     { "name": "camera", "role": "camera", "args": ["--frames", "examples/assets/frames", "--loop"] },
//!     { "name": "frontend", "role": "frontend", "host": "local", "params": "frontend.json" }
//!   ]
//! }
//! ```
//!
//! `params` (optional, for the roles with parameters: frontend, road, localizer, navigator,
//! landmarks, search, motor, saliency, saliency-worker)
//! names the node's `--params` file (`beobot params node --role ROLE` prints one); a relative
//! path is taken from the launch file's folder, so a description and its params files move
//! together.
//!
//! Every node connects to the router's endpoint. `host` (default `local`) says which machine
//! runs a node: `beobot launch FILE --host NAME` starts the router and the nodes of host
//! `NAME` only, so the same file, with the router listening on an address the other machines
//! reach, is run once on each machine. The launcher stops every node it started when one of
//! them fails, when all have finished, or after `--seconds`.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use serde::Deserialize;

use crate::common::CliError;

/// Roles a description may name.
const ROLES: &[&str] = &[
    "camera",
    "frontend",
    "road",
    "landmarks",
    "search",
    "localizer",
    "navigator",
    "motor",
    "sim",
    "saliency",
    "saliency-worker",
    "pong",
    "ping",
];

/// Arguments of `beobot launch`.
#[derive(Debug, clap::Args)]
pub(crate) struct LaunchArgs {
    /// The launch description (JSON).
    file: PathBuf,
    /// Start only the router and nodes of this host.
    #[arg(long, default_value = "local")]
    host: String,
    /// Stop everything after this many seconds.
    #[arg(long)]
    seconds: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Description {
    #[serde(default = "default_robot")]
    robot: String,
    router: RouterDesc,
    nodes: Vec<NodeDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RouterDesc {
    listen: String,
    #[serde(default = "default_host")]
    host: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeDesc {
    name: String,
    role: String,
    #[serde(default)]
    args: Vec<String>,
    #[serde(default = "default_host")]
    host: String,
    #[serde(default)]
    params: Option<PathBuf>,
}

/// Roles that take `--params`.
const ROLES_WITH_PARAMS: &[&str] = &[
    "frontend",
    "road",
    "localizer",
    "navigator",
    "landmarks",
    "search",
    "motor",
    "saliency",
    "saliency-worker",
];

fn default_robot() -> String {
    "beobot".into()
}

fn default_host() -> String {
    "local".into()
}

fn parse(path: &Path) -> Result<Description, CliError> {
    let text = crate::input::read_text(path)?;
    let d: Description = serde_json::from_str(&text).map_err(|e| CliError::at(path, e))?;
    for n in &d.nodes {
        if !ROLES.contains(&n.role.as_str()) {
            return Err(CliError::at(
                path,
                format!(
                    "node {:?}: unknown role {:?} (roles: {})",
                    n.name,
                    n.role,
                    ROLES.join(", ")
                ),
            ));
        }
    }
    for n in &d.nodes {
        if n.params.is_some() && !ROLES_WITH_PARAMS.contains(&n.role.as_str()) {
            return Err(CliError::at(
                path,
                format!(
                    "node {:?}: role {:?} takes no params (roles with params: {})",
                    n.name,
                    n.role,
                    ROLES_WITH_PARAMS.join(", ")
                ),
            ));
        }
    }
    let mut names: Vec<&str> = d.nodes.iter().map(|n| n.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(CliError::at(
            path,
            format!("two nodes are named {:?}", w[0]),
        ));
    }
    Ok(d)
}

/// A node's params file: relative paths start at the launch file's folder.
fn params_path(launch_file: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        return p.to_path_buf();
    }
    launch_file
        .parent()
        .map_or_else(|| p.to_path_buf(), |dir| dir.join(p))
}

struct Running {
    name: String,
    child: Child,
}

fn spawn(exe: &Path, args: &[String], name: &str) -> Result<Running, CliError> {
    let child = Command::new(exe)
        .args(args)
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| CliError::plain(format!("cannot start node {name}: {e}")))?;
    eprintln!("launch: started {name} (pid {})", child.id());
    Ok(Running {
        name: name.to_string(),
        child,
    })
}

/// Starts the description's processes and supervises them.
pub(crate) fn run(args: LaunchArgs) -> Result<ExitCode, CliError> {
    let d = parse(&args.file)?;
    let exe = std::env::current_exe().map_err(CliError::plain)?;
    let mut running = Vec::new();
    let result = (|| {
        if d.router.host == args.host {
            running.push(spawn(
                &exe,
                &[
                    "node".into(),
                    "router".into(),
                    "--robot".into(),
                    d.robot.clone(),
                    "--listen".into(),
                    d.router.listen.clone(),
                ],
                "router",
            )?);
            // Nodes connecting before the router listens retry, but starting it first
            // keeps the first messages.
            std::thread::sleep(Duration::from_millis(300));
        }
        let mut nodes = 0;
        for n in d.nodes.iter().filter(|n| n.host == args.host) {
            let mut a = vec![
                "node".to_string(),
                n.role.clone(),
                "--robot".into(),
                d.robot.clone(),
                "--connect".into(),
                d.router.listen.clone(),
            ];
            if let Some(p) = &n.params {
                a.push("--params".into());
                a.push(params_path(&args.file, p).display().to_string());
            }
            a.extend(n.args.iter().cloned());
            running.push(spawn(&exe, &a, &n.name)?);
            nodes += 1;
        }
        if nodes == 0 {
            return Err(CliError::plain(format!(
                "no node of host {:?} in {}",
                args.host,
                args.file.display()
            )));
        }
        supervise(&mut running, args.seconds)
    })();
    for r in &mut running {
        if r.child.try_wait().ok().flatten().is_none() {
            let _ = r.child.kill();
            let _ = r.child.wait();
        }
    }
    result
}

/// Waits until a node fails (failure), every node but the router has finished (success)
/// or the time is up (success).
fn supervise(running: &mut [Running], seconds: Option<f64>) -> Result<ExitCode, CliError> {
    let deadline = seconds
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map(|s| Instant::now() + Duration::from_secs_f64(s));
    let mut finished = vec![false; running.len()];
    loop {
        for (i, r) in running.iter_mut().enumerate() {
            if finished[i] {
                continue;
            }
            if let Some(status) = r.child.try_wait().map_err(CliError::plain)? {
                finished[i] = true;
                eprintln!("launch: {} exited ({status})", r.name);
                if !status.success() {
                    return Ok(ExitCode::FAILURE);
                }
            }
        }
        let nodes_done = running
            .iter()
            .zip(&finished)
            .all(|(r, &f)| f || r.name == "router");
        if nodes_done || deadline.is_some_and(|d| Instant::now() >= d) {
            return Ok(ExitCode::SUCCESS);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> PathBuf {
        let p = std::env::temp_dir().join(format!(
            "beobot-launch-{}-{}.json",
            std::process::id(),
            text.len()
        ));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn descriptions_are_validated() {
        let ok = write(
            r#"{"router": {"listen": "tcp/127.0.0.1:7447"},
                "nodes": [{"name": "cam", "role": "camera", "args": ["--frames", "x"]},
                          {"name": "nav", "role": "navigator", "host": "jetson"}]}"#,
        );
        let d = parse(&ok).unwrap();
        assert_eq!(d.robot, "beobot");
        assert_eq!(d.nodes[1].host, "jetson");
        assert_eq!(d.nodes[0].host, "local");
        let bad_role = write(
            r#"{"router": {"listen": "tcp/127.0.0.1:1"}, "nodes": [{"name": "x", "role": "teleport"}]}"#,
        );
        assert!(
            parse(&bad_role)
                .unwrap_err()
                .to_string()
                .contains("unknown role \"teleport\"")
        );
        let twice = write(
            r#"{"router": {"listen": "tcp/127.0.0.1:1"}, "nodes": [{"name": "x", "role": "road"}, {"name": "x", "role": "road"}]}"#,
        );
        assert!(parse(&twice).unwrap_err().to_string().contains("two nodes"));
        let unknown =
            write(r#"{"router": {"listen": "tcp/127.0.0.1:1"}, "nodes": [], "color": 1}"#);
        assert!(parse(&unknown).unwrap_err().to_string().contains("color"));
        let params = write(
            r#"{"router": {"listen": "tcp/127.0.0.1:1"}, "nodes": [{"name": "f", "role": "frontend", "params": "f.json"}]}"#,
        );
        let d = parse(&params).unwrap();
        assert_eq!(
            params_path(&params, d.nodes[0].params.as_deref().unwrap()),
            params.parent().unwrap().join("f.json"),
            "relative to the launch file"
        );
        assert_eq!(
            params_path(&params, Path::new("/etc/f.json")),
            PathBuf::from("/etc/f.json")
        );
        let camera_params = write(
            r#"{"router": {"listen": "tcp/127.0.0.1:1"}, "nodes": [{"name": "c", "role": "camera", "params": "c.json"}]}"#,
        );
        assert!(
            parse(&camera_params)
                .unwrap_err()
                .to_string()
                .contains("takes no params")
        );
    }
}
