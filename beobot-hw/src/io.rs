//! Small blocking drivers over any byte stream that implements `std::io::Read + Write` (a
//! serial port type, a TCP stream to an Ethernet Hokuyo on port 10940, or an in-memory replay).
//! No serial-port crate is needed: the caller opens and configures the port (baud rate, 8N1)
//! and hands it over. Feature `io`.

use std::io::{Read, Write};

use crate::error::HwError;
use crate::gx2::{Gx2Command, Gx2Framer, Gx2Reply};
use crate::scip::{Command, Reply, ReplyBody, Scan, ScanGeometry, ScipFramer, encode_command};
use crate::stream::{Framer, StreamDecoder, StreamStats};

/// A driver failure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DriverError {
    /// The port failed.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// The device's bytes or our command did not follow the protocol.
    #[error(transparent)]
    Protocol(#[from] HwError),
    /// The stream ended before the expected reply.
    #[error("stream ended before a reply")]
    Eof,
    /// The reply's echo was not the command that was sent.
    #[error("reply to {got:?}, expected {expected:?}")]
    Mismatch {
        /// What was sent.
        expected: String,
        /// What the echo says.
        got: String,
    },
}

/// Largest read size of a [`MessageReader`], bytes.
pub const MAX_READ_CHUNK: usize = 1 << 20;

/// Reads messages of one protocol from a byte stream, chunk by chunk.
#[derive(Debug)]
pub struct MessageReader<R, F: Framer> {
    port: R,
    decoder: StreamDecoder<F>,
    buf: Vec<u8>,
}

impl<R: Read, F: Framer> MessageReader<R, F> {
    /// Wraps `port`; reads up to `chunk` bytes at a time (`chunk` sizes a buffer, so it is
    /// taken as `1..=MAX_READ_CHUNK`: 0 reads one byte, larger values read `MAX_READ_CHUNK`).
    #[must_use]
    pub fn new(port: R, framer: F, chunk: usize) -> Self {
        Self {
            port,
            decoder: StreamDecoder::new(framer),
            buf: vec![0; chunk.clamp(1, MAX_READ_CHUNK)],
        }
    }

    /// The next message; `Ok(None)` once the stream has ended and everything is consumed.
    ///
    /// # Errors
    /// [`DriverError::Io`] from the port.
    pub fn next_message(&mut self) -> Result<Option<F::Message>, DriverError> {
        loop {
            if let Some(m) = self.decoder.next_message() {
                return Ok(Some(m));
            }
            let n = self.port.read(&mut self.buf)?;
            if n == 0 {
                self.decoder.finish();
                return Ok(self.decoder.next_message());
            }
            self.decoder.push(&self.buf[..n]);
        }
    }

    /// Counters of what was skipped or rejected so far.
    #[must_use]
    pub fn stats(&self) -> StreamStats {
        self.decoder.stats()
    }

    /// The port.
    pub fn port_mut(&mut self) -> &mut R {
        &mut self.port
    }
}

/// A blocking SCIP 2.0 driver (Hokuyo URG/UTM/UXM).
///
/// # Example
/// ```
/// use beobot_hw::io::ScipDriver;
/// use beobot_hw::scip::Command;
/// // An in-memory "sensor" that has already queued its BM reply.
/// let port = std::io::Cursor::new(b"BM\n00P\n\n".to_vec());
/// struct Port(std::io::Cursor<Vec<u8>>, Vec<u8>);
/// impl std::io::Read for Port { fn read(&mut self, b: &mut [u8]) -> std::io::Result<usize> { self.0.read(b) } }
/// impl std::io::Write for Port {
///     fn write(&mut self, b: &[u8]) -> std::io::Result<usize> { self.1.extend(b); Ok(b.len()) }
///     fn flush(&mut self) -> std::io::Result<()> { Ok(()) }
/// }
/// let mut d = ScipDriver::new(Port(port, Vec::new()));
/// let r = d.request(&Command::LaserOn)?;
/// assert_eq!(r.status.as_str(), "00");
/// # Ok::<(), beobot_hw::io::DriverError>(())
/// ```
#[derive(Debug)]
pub struct ScipDriver<T> {
    reader: MessageReader<T, ScipFramer>,
    geometry: Option<ScanGeometry>,
}

impl<T: Read + Write> ScipDriver<T> {
    /// Wraps an open port.
    #[must_use]
    pub fn new(port: T) -> Self {
        Self {
            reader: MessageReader::new(port, ScipFramer::default(), 4096),
            geometry: None,
        }
    }

    /// Sends `cmd` and returns its reply (for MD/MS/ME the acknowledgement block; read the
    /// scans with [`next_reply`](Self::next_reply)). A PP reply updates [`geometry`](Self::geometry).
    ///
    /// # Errors
    /// Port errors, a malformed command, [`DriverError::Eof`], or [`DriverError::Mismatch`]
    /// when the reply echoes another command.
    pub fn request(&mut self, cmd: &Command) -> Result<Reply, DriverError> {
        let bytes = encode_command(cmd, None)?;
        let port = self.reader.port_mut();
        port.write_all(&bytes)?;
        port.flush()?;
        let r = self.next_reply()?;
        let sent = String::from_utf8_lossy(&bytes[..bytes.len() - 1]).into_owned();
        if r.echo != sent {
            return Err(DriverError::Mismatch {
                expected: sent,
                got: r.echo,
            });
        }
        Ok(r)
    }

    /// The next reply block from the sensor (e.g. each scan of an MD/ME run).
    ///
    /// # Errors
    /// Port errors or [`DriverError::Eof`].
    pub fn next_reply(&mut self) -> Result<Reply, DriverError> {
        let r = self.reader.next_message()?.ok_or(DriverError::Eof)?;
        if r.echo == "PP" {
            // A PP reply that is not a valid geometry forgets the old one rather than keep it.
            self.geometry = ScanGeometry::from_reply(&r).ok();
        }
        Ok(r)
    }

    /// Requests one scan (GD/GS, or the first scan of MD/MS/ME after its acknowledgement).
    ///
    /// # Errors
    /// As [`request`](Self::request); [`HwError::Status`] when the sensor refuses.
    pub fn scan(&mut self, cmd: &Command) -> Result<Scan, DriverError> {
        let mut r = self.request(cmd)?;
        if let (Command::Scan(kind, _), ReplyBody::Empty) = (cmd, &r.body)
            && kind.continuous()
            && r.status.as_str() == "00"
        {
            r = self.next_reply()?;
        }
        match r.body {
            ReplyBody::Scan(s) => Ok(s),
            _ => Err(HwError::Status {
                status: r.status.as_str().to_owned(),
            }
            .into()),
        }
    }

    /// Sensor geometry from the last PP reply seen; `None` before one, or when the last one
    /// failed [`ScanGeometry::from_reply`] (call it on that reply for the reason).
    #[must_use]
    pub fn geometry(&self) -> Option<ScanGeometry> {
        self.geometry
    }

    /// Counters of skipped or rejected bytes.
    #[must_use]
    pub fn stats(&self) -> StreamStats {
        self.reader.stats()
    }
}

/// A blocking, polled 3DM-GX2 driver (wired link).
#[derive(Debug)]
pub struct Gx2Driver<T> {
    reader: MessageReader<T, Gx2Framer>,
}

impl<T: Read + Write> Gx2Driver<T> {
    /// Wraps an open port (115 200 bps 8N1).
    #[must_use]
    pub fn new(port: T) -> Self {
        Self {
            reader: MessageReader::new(port, Gx2Framer, 256),
        }
    }

    /// Sends a command and returns the next reply with its header byte (0xFA has no reply and
    /// returns `Ok(None)`).
    ///
    /// # Errors
    /// Port errors, [`DriverError::Eof`].
    pub fn request(&mut self, cmd: &Gx2Command) -> Result<Option<Gx2Reply>, DriverError> {
        let port = self.reader.port_mut();
        port.write_all(&cmd.encode())?;
        port.flush()?;
        if matches!(cmd, Gx2Command::StopContinuous) {
            return Ok(None);
        }
        loop {
            let r = self.reader.next_message()?.ok_or(DriverError::Eof)?;
            // In combined mode a continuous record may come first: skip to our reply.
            if r.command() == cmd.byte() {
                return Ok(Some(r));
            }
        }
    }

    /// The next record (continuous mode).
    ///
    /// # Errors
    /// Port errors, [`DriverError::Eof`].
    pub fn next_record(&mut self) -> Result<Gx2Reply, DriverError> {
        self.reader.next_message()?.ok_or(DriverError::Eof)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scip::{ScanKind, ScanRequest, TimeSync};

    /// One Flexiport log record: time (µs) and payload.
    fn records(path: &str) -> Vec<(u64, Vec<u8>)> {
        let b = std::fs::read(path).unwrap();
        let mut out = Vec::new();
        let mut i = 0;
        while i + 12 <= b.len() {
            let u = |k: usize| u32::from_be_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
            let t = u64::from(u(i)) * 1_000_000 + u64::from(u(i + 4));
            let n = u(i + 8) as usize;
            out.push((t, b[i + 12..i + 12 + n].to_vec()));
            i += 12 + n;
        }
        assert_eq!(i, b.len(), "{path}");
        out
    }

    /// Replays a recorded session: a read record becomes available only once the host has
    /// written everything it had written before that record's time, so a driver that reads
    /// before sending (or sends something else) fails.
    struct Replay {
        reads: Vec<(u64, Vec<u8>)>,
        writes: Vec<(u64, Vec<u8>)>,
        expected: Vec<u8>,
        written: Vec<u8>,
        next_read: usize,
        offset: usize,
    }

    impl Replay {
        fn new(name: &str) -> Self {
            let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/hw/hokuyo/");
            let writes = records(&format!("{dir}{name}.logw"));
            let expected = writes.iter().flat_map(|w| w.1.clone()).collect();
            Self {
                reads: records(&format!("{dir}{name}.logr")),
                writes,
                expected,
                written: Vec::new(),
                next_read: 0,
                offset: 0,
            }
        }

        fn allowed(&self, t: u64) -> bool {
            let before: usize = self
                .writes
                .iter()
                .filter(|w| w.0 <= t)
                .map(|w| w.1.len())
                .sum();
            self.written.len() >= before
        }
    }

    impl Read for Replay {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let Some((t, data)) = self.reads.get(self.next_read) else {
                return Ok(0);
            };
            if !self.allowed(*t) {
                return Err(std::io::Error::other(
                    "driver read before writing its command",
                ));
            }
            let n = buf.len().min(data.len() - self.offset);
            buf[..n].copy_from_slice(&data[self.offset..self.offset + n]);
            self.offset += n;
            if self.offset == data.len() {
                self.next_read += 1;
                self.offset = 0;
            }
            Ok(n)
        }
    }

    impl Write for Replay {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.written.extend_from_slice(buf);
            if !self.expected.starts_with(&self.written) {
                return Err(std::io::Error::other(format!(
                    "unexpected write {:?}",
                    String::from_utf8_lossy(buf)
                )));
            }
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// `VV` × `vv`, then `PP`, `II`, as the HokuyoAIST example sends them.
    fn preamble(d: &mut ScipDriver<Replay>, model: &str, vv: usize) {
        for _ in 0..vv {
            let v = d.request(&Command::Version).unwrap();
            assert!(v.param("PROD").unwrap().contains(model), "{v:?}");
        }
        d.request(&Command::Parameters).unwrap();
        d.request(&Command::Status).unwrap();
    }

    /// A PP reply with the UTM-30LX values and the given AFRT.
    fn pp(afrt: &str) -> Vec<u8> {
        let params = [
            ("DMIN", "23"),
            ("DMAX", "60000"),
            ("ARES", "1440"),
            ("AMIN", "0"),
            ("AMAX", "1080"),
            ("AFRT", afrt),
        ]
        .iter()
        .map(|(k, v)| crate::scip::Param {
            key: (*k).into(),
            value: (*v).into(),
            checksum_ok: true,
        })
        .collect();
        crate::scip::encode_reply(&Reply {
            echo: "PP".into(),
            status: crate::scip::Status(*b"00"),
            body: ReplyBody::Params(params),
        })
        .unwrap()
    }

    #[test]
    fn nonsense_pp_forgets_the_geometry() {
        struct Port(std::io::Cursor<Vec<u8>>);
        impl Read for Port {
            fn read(&mut self, b: &mut [u8]) -> std::io::Result<usize> {
                self.0.read(b)
            }
        }
        impl Write for Port {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let replies = [pp("540"), pp("4294967295")].concat();
        let mut d = ScipDriver::new(Port(std::io::Cursor::new(replies)));
        d.request(&Command::Parameters).unwrap();
        assert_eq!(d.geometry(), Some(ScanGeometry::UTM_30LX));
        d.request(&Command::Parameters).unwrap();
        assert_eq!(d.geometry(), None);
    }

    #[test]
    fn urg_04lx_replay() {
        let mut d = ScipDriver::new(Replay::new("example_urg_04lx"));
        preamble(&mut d, "URG-04LX", 2);
        assert_eq!(d.geometry(), Some(ScanGeometry::URG_04LX));
        assert_eq!(d.request(&Command::LaserOn).unwrap().status.as_str(), "02");
        assert_eq!(
            d.request(&Command::MotorSpeed(0)).unwrap().status.as_str(),
            "03"
        );
        preamble(&mut d, "URG-04LX", 1);
        let s = d
            .scan(&Command::Scan(
                ScanKind::Gd,
                ScanRequest {
                    start_step: 44,
                    end_step: 725,
                    cluster: 1,
                    interval: 0,
                    scans: 0,
                },
            ))
            .unwrap();
        assert_eq!((s.distances_mm.len(), s.timestamp_ms), (682, 6_968_830));
        assert_eq!(s.distances_mm[..4], [392, 392, 391, 385]);
        let port = d.reader.port_mut();
        assert_eq!(port.written, port.expected);
        assert_eq!(d.stats().skipped_bytes, 0);
        assert!(matches!(d.next_reply(), Err(DriverError::Eof)));
    }

    #[test]
    fn utm_30lx_replay() {
        let mut d = ScipDriver::new(Replay::new("example_utm_30lx"));
        preamble(&mut d, "UTM-30LX", 2);
        d.request(&Command::LaserOn).unwrap();
        assert_eq!(
            d.request(&Command::MotorSpeed(0)).unwrap().status.as_str(),
            "04"
        );
        preamble(&mut d, "UTM-30LX", 1);
        let s = d
            .scan(&Command::Scan(
                ScanKind::Me,
                ScanRequest {
                    start_step: 0,
                    end_step: 1080,
                    cluster: 1,
                    interval: 1,
                    scans: 1,
                },
            ))
            .unwrap();
        assert_eq!(
            (s.distances_mm[0], s.intensities[0], s.distances_mm.len()),
            (45, 1809, 1081)
        );
        let port = d.reader.port_mut();
        assert_eq!(port.written, port.expected);
    }

    #[test]
    fn uxm_30lx_e_replay() {
        let mut d = ScipDriver::new(Replay::new("example_uxm_30lx_e"));
        preamble(&mut d, "UXM-30LX-E", 2);
        d.request(&Command::Time(TimeSync::Enter)).unwrap();
        let mut times = Vec::new();
        for _ in 0..10 {
            let r = d.request(&Command::Time(TimeSync::Query)).unwrap();
            let ReplyBody::Time(t) = r.body else {
                panic!("{r:?}")
            };
            times.push(t);
        }
        assert_eq!((times[0], times[9]), (3_292_603, 3_292_611));
        d.request(&Command::Time(TimeSync::Leave)).unwrap();
        assert_eq!(d.request(&Command::LaserOn).unwrap().status.as_str(), "00");
        d.request(&Command::MotorSpeed(0)).unwrap();
        preamble(&mut d, "UXM-30LX-E", 1);
        let s = d
            .scan(&Command::Scan(
                ScanKind::Gd,
                ScanRequest {
                    cluster: 1,
                    ..ScanRequest::steps(0, 760)
                },
            ))
            .unwrap();
        assert_eq!(s.distances_mm[..4], [353, 353, 588, 1311]);
        let port = d.reader.port_mut();
        assert_eq!(port.written, port.expected);
    }

    #[test]
    fn replay_catches_a_wrong_command() {
        let mut d = ScipDriver::new(Replay::new("example_urg_04lx"));
        assert!(matches!(
            d.request(&Command::Parameters),
            Err(DriverError::Io(_))
        ));
    }

    #[test]
    fn gx2_polled() {
        struct Imu(std::collections::VecDeque<u8>);
        impl Read for Imu {
            fn read(&mut self, b: &mut [u8]) -> std::io::Result<usize> {
                self.0.read(b)
            }
        }
        impl Write for Imu {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                // Answer 0xCE with a fixed Euler record.
                if b == [0xCE] {
                    let r = Gx2Reply::Euler {
                        roll_rad: 0.1,
                        pitch_rad: -0.2,
                        yaw_rad: 3.0,
                        timer: 19_660_800,
                    };
                    self.0.extend(crate::gx2::encode_reply(&r));
                }
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let mut d = Gx2Driver::new(Imu(std::collections::VecDeque::new()));
        let r = d.request(&Gx2Command::Euler).unwrap().unwrap();
        assert_eq!(r.timer_s(), Some(1.0));
        assert!(matches!(
            d.request(&Gx2Command::AccelAngRate),
            Err(DriverError::Eof)
        ));
    }
}
