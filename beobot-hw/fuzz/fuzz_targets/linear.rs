#![no_main]
use libfuzzer_sys::fuzz_target;

// Garbage decodes in linear time: the input, repeated to 256 KiB, goes through every framer.
// A quadratic resynchronisation takes seconds per run here and is reported by libFuzzer's
// `-timeout` (see .ci/fuzz); a linear one a fraction of a second.
fuzz_target!(|data: &[u8]| {
    if data.is_empty() {
        return;
    }
    let big: Vec<u8> = data.iter().copied().cycle().take(256 << 10).collect();
    beobot_hw_fuzz::decode_whole(beobot_hw::scip::ScipFramer::default(), &big);
    beobot_hw_fuzz::decode_whole(beobot_hw::pni::PniFramer::new(), &big);
    beobot_hw_fuzz::decode_whole(beobot_hw::pni::Tcm2Framer, &big);
    beobot_hw_fuzz::decode_whole(beobot_hw::nmea::NmeaFramer::default(), &big);
    beobot_hw_fuzz::decode_whole(beobot_hw::gx2::Gx2Framer, &big);
    beobot_hw_fuzz::decode_whole(beobot_hw::gx2::AsppFramer, &big);
    beobot_hw_fuzz::decode_whole(beobot_hw::sabertooth::SabertoothFramer, &big);
    beobot_hw_fuzz::decode_whole(beobot_hw::beopilot::BoardFramer, &big);
});
