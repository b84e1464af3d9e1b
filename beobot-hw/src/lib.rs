//! Pure codecs for the devices of Beobot 2.0 (dissertation Table 2.1 and 5.2): build command
//! frames, parse replies, and stream-decode captures, with no I/O inside the codecs.
//!
//! - [`scip`]: Hokuyo SCIP 2.0 laser range finders (URG-04LX, UTM-30LX, UXM-30LX-E).
//! - [`gx2`]: MicroStrain 3DM-GX2 IMU, wired and wireless (ASPP) framing.
//! - [`nmea`]: NMEA 0183 GPS sentences.
//! - [`pni`]: PNI compass binary protocol (CRC-16/XMODEM) and TCM2 ASCII output.
//! - [`sabertooth`]: Sabertooth packetized serial motor commands.
//! - [`beopilot`]: Beobot's own motor-board status frame and sonar-board frame.
//! - [`odometry`]: encoder ticks → differential-drive pose.
//! - [`stream`]: the shared push/pull streaming decoder with resync counters.
//! - `io` (feature `io`): blocking drivers over any `std::io::Read + Write`.
//!
//! The tests decode real captures under `testdata/hw/`.
//!
//! Input limits: every framer decodes in linear time and bounded memory on any input, however
//! it is chunked; the largest frame and the resynchronisation rule of each are in the crate
//! README ("Input limits") and on each framer. Values decoded from a device or passed as
//! parameters are checked: nonsense gives an [`HwError`], not a wrong number.
#![deny(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

pub mod beopilot;
mod error;
pub mod gx2;
#[cfg(feature = "io")]
pub mod io;
pub mod nmea;
pub mod odometry;
pub mod pni;
pub mod sabertooth;
pub mod scip;
pub mod stream;

pub use error::HwError;

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
