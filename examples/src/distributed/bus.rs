//! The Zenoh session every node opens, and typed publishers and subscribers over it.

use std::marker::PhantomData;
use std::time::Duration;

use zenoh::Wait;
use zenoh::handlers::FifoChannelHandler;
use zenoh::sample::Sample;

use super::msg::{self, Message, WireError};
use crate::common::CliError;

/// How a node joins the bus.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct BusArgs {
    /// Robot name: the second level of every key (`beobot/<robot>/…`).
    #[arg(long, default_value = "beobot")]
    pub(crate) robot: String,
    /// Endpoint(s) to connect to, e.g. `tcp/127.0.0.1:7447` (a router, or another node).
    #[arg(long)]
    pub(crate) connect: Vec<String>,
    /// Endpoint(s) to listen on, e.g. `tcp/0.0.0.0:7447`.
    #[arg(long)]
    pub(crate) listen: Vec<String>,
}

fn zerr(what: &str, e: impl std::fmt::Display) -> CliError {
    CliError::plain(format!("zenoh: {what}: {e}"))
}

/// An open session and the robot's name.
pub(crate) struct Bus {
    pub(crate) session: zenoh::Session,
    pub(crate) robot: String,
}

impl std::fmt::Debug for Bus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bus").field("robot", &self.robot).finish()
    }
}

/// Which Zenoh mode a node runs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mode {
    /// Routes for the others (`beobot node router`).
    Router,
    /// Talks through the router it connects to (every other node).
    Client,
    /// Talks to other peers directly (a node that only listens).
    Peer,
}

impl Bus {
    /// Opens the session: multicast scouting off (endpoints are explicit, so nodes find each
    /// other on any network and tests stay on loopback), TCP only.
    ///
    /// # Errors
    /// Bad endpoints, or a listen address in use.
    pub(crate) fn open(args: &BusArgs, mode: Mode) -> Result<Self, CliError> {
        if args.robot.is_empty() || args.robot.contains(['/', '*', '$', '?', '#']) {
            return Err(CliError::plain(format!(
                "--robot {:?}: a name without / * $ ? #",
                args.robot
            )));
        }
        let mode = match (mode, args.connect.is_empty()) {
            (Mode::Client, true) => Mode::Peer,
            (m, _) => m,
        };
        let mut config = zenoh::Config::default();
        let set = |c: &mut zenoh::Config, k: &str, v: String| {
            c.insert_json5(k, &v)
                .map_err(|e| zerr(&format!("config {k} = {v}"), e))
        };
        let mode_name = match mode {
            Mode::Router => "router",
            Mode::Client => "client",
            Mode::Peer => "peer",
        };
        set(&mut config, "mode", format!("{mode_name:?}"))?;
        set(
            &mut config,
            "scouting/multicast/enabled",
            "false".to_string(),
        )?;
        let list = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
        if !args.connect.is_empty() {
            set(&mut config, "connect/endpoints", list(&args.connect))?;
        }
        // A router with no --listen still needs an endpoint; Zenoh's default is port 7447.
        if !args.listen.is_empty() {
            set(&mut config, "listen/endpoints", list(&args.listen))?;
        } else if mode != Mode::Router {
            set(&mut config, "listen/endpoints", "[]".to_string())?;
        }
        let session = zenoh::open(config)
            .wait()
            .map_err(|e| zerr("cannot open the session", e))?;
        Ok(Self {
            session,
            robot: args.robot.clone(),
        })
    }

    /// The full key of a message's topic.
    pub(crate) fn key<M: Message>(&self) -> String {
        msg::key(&self.robot, M::TOPIC)
    }

    /// A publisher of `M` on its topic.
    pub(crate) fn publisher<M: Message>(&self) -> Result<Publisher<M>, CliError> {
        let key = self.key::<M>();
        let inner = self
            .session
            .declare_publisher(key.clone())
            .wait()
            .map_err(|e| zerr(&format!("publisher on {key}"), e))?;
        Ok(Publisher {
            inner,
            key,
            _m: PhantomData,
        })
    }

    /// A subscriber to `M` on its topic.
    pub(crate) fn subscriber<M: Message>(&self) -> Result<Subscriber<M>, CliError> {
        let key = self.key::<M>();
        let inner = self
            .session
            .declare_subscriber(key.clone())
            .wait()
            .map_err(|e| zerr(&format!("subscriber on {key}"), e))?;
        Ok(Subscriber {
            inner,
            _m: PhantomData,
        })
    }

    /// Closes the session (the peers see this node leave at once).
    pub(crate) fn close(self) {
        let _ = self.session.close().wait();
    }
}

/// Publishes one message type.
pub(crate) struct Publisher<M> {
    inner: zenoh::pubsub::Publisher<'static>,
    key: String,
    _m: PhantomData<M>,
}

impl<M: Message> Publisher<M> {
    /// Encodes and sends `m`.
    pub(crate) fn put(&self, m: &M) -> Result<(), CliError> {
        let bytes = msg::encode(m).map_err(CliError::plain)?;
        self.inner
            .put(bytes)
            .wait()
            .map_err(|e| zerr(&format!("put on {}", self.key), e))
    }
}

/// Receives one message type.
pub(crate) struct Subscriber<M> {
    inner: zenoh::pubsub::Subscriber<FifoChannelHandler<Sample>>,
    _m: PhantomData<M>,
}

impl<M: Message> Subscriber<M> {
    /// The next message within `timeout`: `None` when none came, `Some(Err)` for a payload
    /// that is not a valid `M` (another version, say).
    pub(crate) fn recv_timeout(&self, timeout: Duration) -> Option<Result<M, WireError>> {
        let sample = self.inner.recv_timeout(timeout).ok().flatten()?;
        Some(msg::decode(&sample.payload().to_bytes()))
    }

    /// The most recent message already received, dropping older ones (for inputs where only
    /// the latest matters, such as the road or the pose).
    pub(crate) fn latest(&self) -> Option<Result<M, WireError>> {
        let mut last = None;
        while let Ok(Some(s)) = self.inner.try_recv() {
            last = Some(s);
        }
        last.map(|s| msg::decode(&s.payload().to_bytes()))
    }
}
