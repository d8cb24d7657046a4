//! The online recogniser's `push` on decoded samples: bad ones are rejected, nothing panics,
//! and the final segments tile the accepted samples.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let samples = skillseg_fuzz::decode_samples(data);
    skillseg_fuzz::recognise_online(skillseg_fuzz::model(), &samples);
});
