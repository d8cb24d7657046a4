//! Atomic writes, JSON helpers and directory listing.

use skillseg_io::{list_demonstrations, read_json, write_atomic, write_atomic_private, write_json};
use std::collections::BTreeMap;
use std::io;

#[test]
fn a_failed_atomic_write_leaves_the_old_file_and_no_temporary() {
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("report.txt");
    write_atomic(&path, |w| w.write_all(b"old")).unwrap();
    let err = write_atomic(&path, |w| {
        w.write_all(b"half of the new")?;
        Err(io::Error::other("interrupted"))
    })
    .unwrap_err();
    assert!(err.to_string().contains("report.txt: interrupted"), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    let entries: Vec<_> = std::fs::read_dir(directory.path()).unwrap().collect();
    assert_eq!(entries.len(), 1, "the temporary file is removed");
    write_atomic(&path, |w| w.write_all(b"new")).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"new");
}

#[cfg(unix)]
#[test]
fn atomic_writes_get_ordinary_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("model.json");
    write_json(&path, &[1, 2, 3]).unwrap();
    let mode = std::fs::metadata(&path).unwrap().permissions().mode();
    assert_eq!(
        mode & 0o044,
        0o044,
        "readable by group and others (umask 022): {mode:o}"
    );
}

#[cfg(unix)]
#[test]
fn private_atomic_writes_are_for_the_owner_only() {
    use std::os::unix::fs::PermissionsExt;
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("token");
    write_atomic_private(&path, |w| w.write_all(b"secret")).unwrap();
    let mode = std::fs::metadata(&path).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o600, "{mode:o}");
    assert_eq!(std::fs::read(&path).unwrap(), b"secret");
}

#[test]
fn json_round_trips_and_parse_errors_give_the_position() {
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("values.json");
    let value: BTreeMap<String, Vec<f64>> = [("a".to_owned(), vec![0.1 + 0.2, -1e-300])].into();
    write_json(&path, &value).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("\n  \"a\""), "pretty: {text}");
    assert_eq!(
        read_json::<BTreeMap<String, Vec<f64>>>(&path).unwrap(),
        value
    );
    std::fs::write(&path, "{\n  \"a\": [1,\n  oops]\n}").unwrap();
    let err = read_json::<BTreeMap<String, Vec<f64>>>(&path).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("values.json") && message.contains("line 3"),
        "{message}"
    );
    let missing = read_json::<Vec<f64>>(directory.path().join("none.json")).unwrap_err();
    assert!(missing.to_string().contains("none.json: cannot read"));
}

#[test]
fn json_floats_round_trip_bit_exactly() {
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("floats.json");
    // Values whose shortest form has 16-17 digits, where fast float parsing can be a bit off.
    let values: Vec<f64> = (1..2000)
        .map(|i| (f64::from(i) * 0.1).sqrt() / 7.0 - 0.024_999_999_999_999_99 * f64::from(i))
        .collect();
    write_json(&path, &values).unwrap();
    let back: Vec<f64> = read_json(&path).unwrap();
    for (a, b) in values.iter().zip(&back) {
        assert_eq!(a.to_bits(), b.to_bits(), "{a} read back as {b}");
    }
}

#[test]
fn listing_finds_csv_and_csv_gz_in_order() {
    let directory = tempfile::tempdir().unwrap();
    for name in [
        "b.csv",
        "a.CSV.GZ",
        "c.csv.gz",
        "notes.txt",
        ".b.csv.123.tmp",
        ".hidden.csv",
    ] {
        std::fs::write(directory.path().join(name), "").unwrap();
    }
    std::fs::create_dir(directory.path().join("d.csv")).unwrap();
    let names: Vec<String> = list_demonstrations(directory.path())
        .unwrap()
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["a.CSV.GZ", "b.csv", "c.csv.gz"]);
    assert!(list_demonstrations(directory.path().join("none")).is_err());
}
