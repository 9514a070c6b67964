//! No reader panics on any bytes: arbitrary input, and real files with random damage (byte
//! flips, inserted bytes, cut ranges, repeated lines). Every error must also render with
//! miette, which checks that its span lies inside the decoded text.

use dvti::data::excitation::{parse_excitation, LengthUnit};
use dvti::data::strain::{parse_allocation, parse_strain_record};
use dvti::data::wagon::parse_wagon;
use dvti::data::{parse_benkelman, parse_wheel_load, DataError};
use miette::{GraphicalReportHandler, GraphicalTheme};
use proptest::prelude::*;
use std::path::Path;

fn render_ok(e: &DataError) {
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .render_report(&mut out, e)
        .unwrap_or_else(|_| panic!("diagnostic failed to render: {e}"));
    assert!(
        out.contains(e.file()),
        "rendered diagnostic names the file: {out}"
    );
    if let (Some(line), Some(column)) = (e.line(), e.column()) {
        assert!(line >= 1 && column >= 1, "{e}");
    }
}

/// Feeds bytes to every reader; errors must render.
fn all_readers(bytes: &[u8]) {
    let results: [Result<(), DataError>; 8] = [
        parse_benkelman("f.csv", bytes).map(|_| ()),
        parse_wagon("w.csv", bytes).map(|_| ()),
        parse_strain_record("s.csv", bytes).map(|_| ()),
        parse_allocation("a.csv", bytes).map(|_| ()),
        parse_excitation("e.txt", bytes, Some(LengthUnit::Mm)).map(|_| ()),
        parse_excitation("e.txt", bytes, None).map(|_| ()),
        parse_wheel_load("q.csv", bytes, "ws1.right", true).map(|_| ()),
        parse_wheel_load("q.csv", bytes, "ws1.right", false).map(|_| ()),
    ];
    for r in results {
        if let Err(e) = r {
            for p in e.all() {
                render_ok(p);
            }
        }
    }
}

fn real(name: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/data")
            .join(name),
    )
    .unwrap()
}

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/data")
            .join(name),
    )
    .unwrap()
}

fn seeds() -> Vec<Vec<u8>> {
    let excitation = b"header.begin\ndata.type=1\n! units: s [m], Delta-y [mm], Delta-z [mm]\n\
header.end\n!s Delta-y Delta-z Delta-phi Delta-g\n0 0 0 0 0\n0.01 -0.00025889 0.00678842 0.00191452 -0.18\n"
        .to_vec();
    let strain = b"t_s,a,b\n0,1.5,2\n0.001,1.7,2.5\n".to_vec();
    let alloc = b"channel,position_m,kind,rail,seat\na,1.8,D,L,3\nb,2.4,G,R,\n".to_vec();
    vec![
        real("section4_inside.csv"),
        real("section3_field_side.csv"),
        fixture("wagon_obb11lr.csv"),
        excitation,
        strain,
        alloc,
    ]
}

#[derive(Debug, Clone)]
enum Damage {
    Flip(usize, u8),
    Insert(usize, Vec<u8>),
    Cut(usize, usize),
    RepeatLine(usize),
}

fn apply(mut bytes: Vec<u8>, damage: &[Damage]) -> Vec<u8> {
    for d in damage {
        let n = bytes.len().max(1);
        match d {
            Damage::Flip(i, b) => {
                if let Some(x) = bytes.get_mut(i % n) {
                    *x ^= b | 1;
                }
            }
            Damage::Insert(i, ins) => {
                let at = (i % (bytes.len() + 1)).min(bytes.len());
                bytes.splice(at..at, ins.iter().copied());
            }
            Damage::Cut(i, len) => {
                let a = i % n;
                let b = (a + len).min(bytes.len());
                if a < b {
                    bytes.drain(a..b);
                }
            }
            Damage::RepeatLine(i) => {
                let text = bytes.clone();
                let lines: Vec<&[u8]> = text.split_inclusive(|c| *c == b'\n').collect();
                if !lines.is_empty() {
                    let k = i % lines.len();
                    let mut out = Vec::new();
                    for (j, l) in lines.iter().enumerate() {
                        out.extend_from_slice(l);
                        if j == k {
                            out.extend_from_slice(l);
                        }
                    }
                    bytes = out;
                }
            }
        }
    }
    bytes
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Damage::Flip(i, b)),
        (
            any::<usize>(),
            prop::collection::vec(
                prop_oneof![
                    Just(b','),
                    Just(b';'),
                    Just(b'\n'),
                    Just(b'\r'),
                    Just(b'@'),
                    Just(b'"'),
                    Just(b'-'),
                    Just(b'.'),
                    Just(0xc3),
                    Just(0xb6),
                    Just(0xff),
                    any::<u8>()
                ],
                1..6,
            )
        )
            .prop_map(|(i, v)| Damage::Insert(i, v)),
        (any::<usize>(), 1usize..400).prop_map(|(i, l)| Damage::Cut(i, l)),
        any::<usize>().prop_map(Damage::RepeatLine),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Arbitrary bytes.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        all_readers(&bytes);
    }

    /// Text made of the formats' own characters, which reaches deeper than random bytes.
    #[test]
    fn format_alphabet_never_panics(s in "[0-9a-z_@;,.\\-\t \n\r\"#>!=\\[\\]öä]{0,400}") {
        all_readers(s.as_bytes());
        let with_header = format!("loaded_seat,measured_seat,offset_m,deflection_mm\n{s}");
        all_readers(with_header.as_bytes());
        let with_wagon = format!("Gleis;x\n3;Position;Pfeilhöhe;Spur;Querhöhe;Verwindung;A1;A2;Gradient;Radius\n@\n{s}");
        all_readers(with_wagon.as_bytes());
    }

    /// Real files with random damage.
    #[test]
    fn damaged_real_files_never_panic(
        which in 0usize..6,
        damage in prop::collection::vec(damage(), 1..5),
    ) {
        let seed = seeds().swap_remove(which);
        all_readers(&apply(seed, &damage));
    }
}

/// The undamaged seeds read without error (so the damage is what the properties exercise).
#[test]
fn seeds_are_valid() {
    let s = seeds();
    assert!(parse_benkelman("a", &s[0]).is_ok());
    assert!(parse_benkelman("b", &s[1]).is_ok());
    assert!(parse_wagon("c", &s[2]).is_ok());
    assert!(parse_excitation("d", &s[3], None).is_ok());
    assert!(parse_strain_record("e", &s[4]).is_ok());
    assert!(parse_allocation("f", &s[5]).is_ok());
}
