#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = beobot_hw::nmea::parse_sentence(data);
    beobot_hw_fuzz::check(beobot_hw::nmea::NmeaFramer::default(), data);
});
