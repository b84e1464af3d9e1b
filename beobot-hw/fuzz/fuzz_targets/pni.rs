#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(f) = beobot_hw::pni::parse_frame(data) {
        let _ = beobot_hw::pni::parse_message(&f);
    }
    let _ = beobot_hw::pni::parse_tcm2(data);
    beobot_hw_fuzz::check(beobot_hw::pni::PniFramer::new(), data);
    beobot_hw_fuzz::check(beobot_hw::pni::Tcm2Framer, data);
});
