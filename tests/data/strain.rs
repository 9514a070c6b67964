//! Rail-foot strain records and channel allocation (FORMATS.md §4), with the cross-check that
//! every recorded channel is allocated.

use dvti::data::strain::{allocate, parse_allocation, parse_strain_record, GaugeKind, RailSide};
use dvti::data::DataErrorKind;

/// A generated record: two axles (Gaussian strain pulses of 300 µm/m) passing three gauges,
/// 1 kHz for 0.5 s.
fn record_text() -> String {
    let mut s = String::from("# generated: 2 axles, 3 gauges\nt_s,2510 CH=2,G36 CH=3,2509 CH=9\n");
    for i in 0..500 {
        let t = f64::from(i) * 1e-3;
        let pulse = |t0: f64| 300.0 * (-((t - t0) / 0.01f64).powi(2)).exp();
        let v = [
            pulse(0.1) + pulse(0.2),
            pulse(0.15) + pulse(0.25),
            pulse(0.2) + pulse(0.3),
        ];
        s.push_str(&format!("{t},{:.3},{:.3},{:.3}\n", v[0], v[1], v[2]));
    }
    s
}

const ALLOCATION: &str = "channel,position_m,kind,rail,seat\n\
                          2510 CH=2,1.8,D,L,3\n\
                          G36 CH=3,12.3,G,R,20\n\
                          2509 CH=9,1.8,d,r,\n\
                          2512 CH=6,19.2,D,L,32\n";

/// Strains come out in m/m, allocations typed, the unused allocation listed.
#[test]
fn record_and_allocation_read_and_pair() {
    let rec = parse_strain_record("run1.csv", record_text().as_bytes()).unwrap();
    assert_eq!(rec.channels, vec!["2510 CH=2", "G36 CH=3", "2509 CH=9"]);
    assert_eq!(rec.time_s.len(), 500);
    assert_eq!(rec.line[0], 3);
    // Peak of channel 1 at t = 0.1 s: 300 µm/m (plus a negligible tail of the second pulse).
    let ch = rec.channel("2510 CH=2").unwrap();
    assert!((ch[100] - 300e-6).abs() < 1e-9, "{}", ch[100]);
    let table = parse_allocation("alloc.csv", ALLOCATION.as_bytes()).unwrap();
    assert_eq!(table.channels.len(), 4);
    let m = allocate(rec, &table).unwrap();
    assert_eq!(m.allocation[1].kind, GaugeKind::OverSeat);
    assert_eq!(m.allocation[1].rail, RailSide::Right);
    assert_eq!(m.allocation[1].seat, Some(20));
    assert_eq!(m.allocation[2].kind, GaugeKind::BetweenSleepers);
    assert_eq!(m.allocation[2].rail, RailSide::Right);
    assert_eq!(m.allocation[2].seat, None);
    assert_eq!(m.allocation[0].position_m, 1.8);
    assert_eq!(m.unused_allocations, vec!["2512 CH=6"]);
    assert_eq!(m.allocation[1].location_label(), "R 12.3 G");
    assert!((m.record.sample_rate_hz().unwrap() - 1000.0).abs() < 1e-6);
}

/// Dropouts (empty or NaN cells) stay as NaN; a gap in the time grid is not a sampling rate.
#[test]
fn dropouts_and_sampling_grid() {
    let text = "t_s,a,b\n0.000,1,2\n0.001,,2\n0.002,NaN,3\n0.003,4,5\n";
    let r = parse_strain_record("r.csv", text.as_bytes()).unwrap();
    let a = r.channel("a").unwrap();
    assert!(a[1].is_nan() && a[2].is_nan());
    assert!((a[3] - 4e-6).abs() < 1e-18);
    assert!((r.sample_rate_hz().unwrap() - 1000.0).abs() < 1e-6);
    let gap = "t_s,a\n0.000,1\n0.001,2\n0.002,2\n0.005,3\n";
    let e = parse_strain_record("g.csv", gap.as_bytes())
        .unwrap()
        .sample_rate_hz()
        .unwrap_err();
    assert_eq!((e.kind(), e.line()), (DataErrorKind::BadStep, Some(5)));
}

/// A recorded channel missing from the allocation is an error on its header cell.
#[test]
fn unallocated_channel_is_an_error_on_its_header_cell() {
    let rec = parse_strain_record("run1.csv", record_text().as_bytes()).unwrap();
    let alloc = ALLOCATION.replace("G36 CH=3,12.3,G,R,20\n", "");
    let table = parse_allocation("alloc.csv", alloc.as_bytes()).unwrap();
    let e = allocate(rec, &table).unwrap_err();
    assert_eq!(e.kind(), DataErrorKind::Unallocated);
    // Line 2 of the record, column 15: `t_s,2510 CH=2,` is 14 characters.
    assert_eq!((e.line(), e.column()), (Some(2), Some(15)));
    assert!(
        e.to_string()
            .contains("`G36 CH=3` has no allocation in `alloc.csv`"),
        "{e}"
    );
}

/// Bad records and allocations name line and column.
#[test]
fn bad_input() {
    let rec = |t: &str| parse_strain_record("r.csv", t.as_bytes()).unwrap_err();
    let e = rec("time,a\n0,1\n");
    assert_eq!(
        (e.kind(), e.line(), e.column()),
        (DataErrorKind::MissingColumn, Some(1), Some(1))
    );
    let e = rec("t_s,a,a\n0,1,2\n");
    assert_eq!(
        (e.kind(), e.column()),
        (DataErrorKind::DuplicateColumn, Some(7))
    );
    let e = rec("t_s,a\n0,1\n0.001,x\n");
    assert_eq!(
        (e.kind(), e.line(), e.column()),
        (DataErrorKind::NotANumber, Some(3), Some(7))
    );
    let e = rec("t_s,a\n0,1\n0,2\n");
    assert_eq!(
        (e.kind(), e.line()),
        (DataErrorKind::NotIncreasing, Some(3))
    );
    let e = rec("t_s,a,b\n0,1\n");
    assert_eq!(
        (e.kind(), e.line()),
        (DataErrorKind::MissingColumn, Some(2))
    );
    assert_eq!(rec("t_s,a\n").kind(), DataErrorKind::Empty);

    let alloc = |t: &str| parse_allocation("a.csv", t.as_bytes()).unwrap_err();
    let e = alloc("channel,position_m,kind,rail\na,1.0,X,L\n");
    assert_eq!(
        (e.kind(), e.line(), e.column()),
        (DataErrorKind::BadValue, Some(2), Some(7))
    );
    let e = alloc("channel,position_m,kind,rail\na,1.0,D,M\n");
    assert_eq!((e.kind(), e.column()), (DataErrorKind::BadValue, Some(9)));
    let e = alloc("channel,position_m,kind,rail\na,1.0,D,L\na,2.0,G,R\n");
    assert_eq!((e.kind(), e.line()), (DataErrorKind::Unallocated, Some(3)));
    let e = alloc("channel,position,kind,rail\n");
    assert_eq!(e.kind(), DataErrorKind::UnexpectedColumn);
    assert_eq!(e.help_text(), Some("did you mean `position_m`?"));
    let e = alloc("channel,position_m,kind,rail,seat\na,1.0,D,L,3.5\n");
    assert_eq!(e.kind(), DataErrorKind::NotAnInteger);
}
