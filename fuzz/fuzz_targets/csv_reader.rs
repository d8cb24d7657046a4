//! The CSV reader on arbitrary bytes: never a panic; a file it accepts writes back to text
//! that reads as the same samples.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skillseg_io::{DemoReader, Repairs, write_csv};

fuzz_target!(|data: &[u8]| {
    // The first byte chooses the repairs, so both strict and repairing reading are explored.
    let Some((&choice, text)) = data.split_first() else {
        return;
    };
    let repairs = Repairs {
        truncated_last_line: choice & 1 != 0,
        repeated_lines: choice & 2 != 0,
    };
    let Ok(reader) = DemoReader::new(text, "fuzz.csv") else {
        return;
    };
    let Ok((demo, _)) = reader.with_repairs(repairs).read_all_repaired() else {
        return;
    };
    let written = write_csv(Vec::new(), &demo).expect("writing to memory cannot fail");
    let again = DemoReader::new(&written[..], "again.csv")
        .and_then(DemoReader::read_all)
        .expect("what the writer writes, the reader reads");
    assert_eq!(demo.samples(), again.samples());
    assert_eq!(demo.labels(), again.labels());
});
