//! Closed-form tables of the dissertation (THESIS.md): Table 2's worked example, Table 41 and
//! the §6.4 limit curve, each against the published numbers with the stated tolerance.

use dvti::analytic::{
    db1993, limit_curve, speed_factor, AnalyticError, Db1993, TrackQuality, TrainType, T_99_7,
};
use dvti::report::format::fixed;
use dvti::report::{Cell, Table};

fn passenger(q_kn: f64, v: f64, n: f64) -> Db1993 {
    Db1993 {
        static_wheel_load_n: q_kn * 1e3,
        speed_kmh: v,
        t: T_99_7,
        n,
        train: TrainType::Passenger,
    }
}

/// Table 2 worked example: Q = 105 kN, very good track (n = 0.10), passenger train:
/// 144.8 kN at 160 km/h and 156.4 kN at 300 km/h. Tolerance 0.05 kN (the text's rounding).
#[test]
fn table2_worked_example() {
    for (v, expected_kn) in [(160.0, 144.8), (300.0, 156.4)] {
        let r = db1993(&passenger(105.0, v, TrackQuality::VeryGood.n())).unwrap();
        let got = r.max_wheel_load_n / 1e3;
        assert!(
            (got - expected_kn).abs() <= 0.05,
            "{v} km/h: {got} kN vs {expected_kn} kN"
        );
    }
    // The text quotes the whole factor 1.489 at 300 km/h (§6.4).
    let r = db1993(&passenger(105.0, 300.0, 0.10)).unwrap();
    assert_eq!(fixed(r.dynamic_factor, 3), "1.489");
}

/// Table 41, all five rows: φ to the table's 3 decimals exactly; DLF % within 0.1 (one unit
/// of the table's last digit). Exact t·n·φ gives 48.95, 45.00, 56.84, 69.47 and 78.95 %; the
/// table prints 49.0, 45.0, 56.9, 69.5 and 79.0: it multiplied the rounded φ (0.3 × 1.632 =
/// 0.4896 → 49.0, 0.75 × 1.053 = 0.78975 → 79.0), and row 333 is 0.06 above even that.
#[test]
fn table41_all_rows() {
    let rows = [
        ("611", 300.0, 0.10, "1.632", 49.0),
        ("522", 250.0, 0.10, "1.500", 45.0),
        ("333", 160.0, 0.15, "1.263", 56.9),
        ("244", 120.0, 0.20, "1.158", 69.5),
        ("154", 80.0, 0.25, "1.053", 79.0),
    ];
    let mut table = Table::new("table41", "Analytical dynamic loading factor (DB 1993)")
        .column("XYZ", None)
        .column("V", Some("km/h"))
        .column("t", None)
        .column("n", None)
        .column("φ", None)
        .column("DLF", Some("%"));
    for (xyz, v, n, phi_table, dlf_table) in rows {
        let r = db1993(&passenger(105.0, v, n)).unwrap();
        assert_eq!(fixed(r.phi, 3), phi_table, "{xyz}: φ");
        let dlf = r.dlf * 100.0;
        assert!(
            (dlf - dlf_table).abs() <= 0.1,
            "{xyz}: DLF {dlf} % vs {dlf_table} %"
        );
        table = table.row(vec![
            Cell::text(xyz),
            Cell::num(v, 0),
            Cell::num(T_99_7, 1),
            Cell::num(n, 2),
            Cell::num(r.phi, 3),
            Cell::num(dlf, 1),
        ]);
    }
    insta::assert_snapshot!("table41", dvti::report::render::table_csv(&table).unwrap());
}

/// §6.4 limit curve: 1.35 at 300 km/h (1.3488 exactly); increasing with speed; outside
/// 60–300 km/h an error.
#[test]
fn limit_curve_values_and_range() {
    let r = limit_curve(105e3, 300.0).unwrap();
    assert!((r.dynamic_factor - 1.3488).abs() < 1e-12);
    assert_eq!(fixed(r.dynamic_factor, 2), "1.35");
    assert!((r.max_wheel_load_n - 105e3 * 1.3488).abs() < 1e-6);
    let at60 = limit_curve(105e3, 60.0).unwrap();
    assert!((at60.dlf - 131_600.0 / 625_000.0).abs() < 1e-15);
    let mut last = 0.0;
    for v in (60..=300).step_by(10) {
        let d = limit_curve(1.0, f64::from(v)).unwrap().dlf;
        assert!(d > last);
        last = d;
    }
    for v in [59.9, 300.1, -10.0] {
        assert!(
            matches!(
                limit_curve(105e3, v),
                Err(AnalyticError::OutOfRange { name: "speed", .. })
            ),
            "{v}"
        );
    }
    assert!(matches!(
        limit_curve(105e3, f64::NAN),
        Err(AnalyticError::NotFinite { .. })
    ));
    assert!(matches!(
        limit_curve(0.0, 200.0),
        Err(AnalyticError::OutOfRange { .. })
    ));
    // The curve lies below the DB 1993 estimate for very good track at every valid speed, as the
    // dissertation concludes (1.35 vs 1.49 at 300 km/h).
    for v in (60..=300).step_by(20) {
        let v = f64::from(v);
        let db = db1993(&passenger(105.0, v, 0.10)).unwrap().dynamic_factor;
        assert!(limit_curve(1.0, v).unwrap().dynamic_factor < db, "{v} km/h");
    }
}

/// Speed factor: the two expressions, φ = 1 at and below 60 km/h, negative speed an error.
#[test]
fn speed_factor_domain() {
    assert_eq!(speed_factor(60.0, TrainType::Passenger).unwrap(), 1.0);
    assert_eq!(speed_factor(30.0, TrainType::Freight).unwrap(), 1.0);
    assert_eq!(speed_factor(0.0, TrainType::Passenger).unwrap(), 1.0);
    assert!((speed_factor(140.0, TrainType::Freight).unwrap() - 1.5).abs() < 1e-15);
    assert!((speed_factor(250.0, TrainType::Passenger).unwrap() - 1.5).abs() < 1e-15);
    assert!(speed_factor(-1.0, TrainType::Passenger).is_err());
    assert!(speed_factor(f64::INFINITY, TrainType::Passenger).is_err());
    let bad = Db1993 {
        n: 0.0,
        ..Db1993::default()
    };
    assert!(db1993(&bad).is_err());
    // Track quality classes carry Table 2's factors.
    let ns: Vec<f64> = [
        TrackQuality::VeryGood,
        TrackQuality::Good,
        TrackQuality::Bad,
        TrackQuality::VeryBad,
    ]
    .iter()
    .map(|q| q.n())
    .collect();
    assert_eq!(ns, vec![0.10, 0.15, 0.20, 0.25]);
}
