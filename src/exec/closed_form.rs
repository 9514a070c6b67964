//! The closed-form stage: Zimmermann (Table 1), DB 1993 (Table 2, Table 41), the §6.4 limit
//! curve, the minimum measurement length (Table 6) and λ = V/f (Table 42).
//!
//! Every result comes from the solver/analytic functions. Beside each computed value the
//! output keeps the dissertation's printed value from [`reference`], only where the analysis
//! has the dissertation's inputs (a comparison, never a result); `report` lays them out as the
//! dissertation prints them.

use super::{check_finite, Exec, ExecError, StageCtx};
use crate::analytic::{self, Db1993 as DbInput, Db1993Result, LimitCurveResult, TrainType};
use crate::ir::{self, AnalysisKind, TrainKind};
use crate::plan::{Outputs, Stage, StageHasher, StageId};
use crate::syntax::Span;
use dvti_fem::{series, zimmermann, Zimmermann, ZimmermannInput};
use dvti_signal::{excited_wavelength, minimum_measurement_length, MinLength, MinLengthParams};

/// The dissertation's printed values (THESIS.md), each citing its table. Inputs are stored
/// too, so a value is only shown beside a computation with the same inputs.
pub mod reference {
    /// Table 1 (Zimmermann, 60E2, a = 600 mm, Q = 100 kN, F = 546 000 mm²), one column.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Table1Column {
        /// Pad stiffness, kN/mm (input).
        pub pad_kn_mm: f64,
        /// Ballast stiffness, kN/mm (input; the merged cell "125").
        pub ballast_kn_mm: f64,
        /// System stiffness C, kN/mm.
        pub c_kn_mm: f64,
        /// Maximum rail deflection y0, mm.
        pub y0_mm: f64,
        /// Maximum rail-seat load S, kN.
        pub s_kn: f64,
        /// Ballast surface pressure p, N/mm².
        pub p_n_mm2: f64,
        /// σz at the bottom of 30 cm ballast, N/mm² (not reproduced: no load spreading given).
        pub sigma_z_n_mm2: f64,
    }
    /// Table 1: soft pad, stiff pad.
    pub const TABLE1: [Table1Column; 2] = [
        Table1Column {
            pad_kn_mm: 40.0,
            ballast_kn_mm: 125.0,
            c_kn_mm: 30.3,
            y0_mm: 1.17,
            s_kn: 35.5,
            p_n_mm2: 0.13,
            sigma_z_n_mm2: 0.06,
        },
        Table1Column {
            pad_kn_mm: 500.0,
            ballast_kn_mm: 125.0,
            c_kn_mm: 100.0,
            y0_mm: 0.48,
            s_kn: 47.9,
            p_n_mm2: 0.18,
            sigma_z_n_mm2: 0.09,
        },
    ];
    /// Table 1 inputs: EI of 60E2 (E = 210 000 N/mm², I = 3038 cm⁴), N·m².
    pub const TABLE1_EI: f64 = 210.0e9 * 3038.0e-8;
    /// Table 1 inputs: sleeper spacing, m.
    pub const TABLE1_SPACING: f64 = 0.6;
    /// Table 1 inputs: static wheel load, N.
    pub const TABLE1_LOAD: f64 = 100.0e3;
    /// Table 1 inputs: B70 contact area F, m².
    pub const TABLE1_AREA: f64 = 0.546;
    /// Table 2 worked example (t = 3, passenger): (Q kN, V km/h, n, max Q kN).
    pub const TABLE2: [(f64, f64, f64, f64); 2] =
        [(105.0, 160.0, 0.10, 144.8), (105.0, 300.0, 0.10, 156.4)];
    /// Table 41 (t = 3, passenger): (XYZ, V km/h, n, φ, DLF %).
    pub const TABLE41: [(&str, f64, f64, f64, f64); 5] = [
        ("611", 300.0, 0.10, 1.632, 49.0),
        ("522", 250.0, 0.10, 1.500, 45.0),
        ("333", 160.0, 0.15, 1.263, 56.9),
        ("244", 120.0, 0.20, 1.158, 69.5),
        ("154", 80.0, 0.25, 1.053, 79.0),
    ];
    /// §6.4: the limit curve gives 1.35 at 300 km/h; DB 1993 (n = 0.10, passenger) 1.489.
    pub const LIMIT_AT_300: (f64, f64, f64) = (300.0, 1.35, 1.489);
    /// Table 6 (f = 1 Hz, 8 repeats, rounded down to 50 m): (V km/h, λ m, min length m).
    pub const TABLE6: [(f64, f64, f64); 3] = [
        (160.0, 44.4, 350.0),
        (250.0, 69.4, 550.0),
        (300.0, 83.3, 650.0),
    ];
    /// Table 42 speeds, km/h.
    pub const TABLE42_SPEEDS: [f64; 7] = [80.0, 120.0, 160.0, 200.0, 250.0, 300.0, 350.0];
    /// Table 42: (f Hz, λ m per speed). The 20 Hz, 160 km/h entry is printed 2.20 (of 2.22).
    pub const TABLE42: [(f64, [f64; 7]); 2] = [
        (4.5, [4.94, 7.41, 9.88, 12.35, 15.43, 18.52, 21.60]),
        (20.0, [1.11, 1.67, 2.20, 2.78, 3.47, 4.17, 4.86]),
    ];
}

/// One Zimmermann case: the series stiffness, the solution, its deflection line and, for the
/// dissertation's inputs, Table 1's printed column.
#[derive(Debug, Clone, PartialEq)]
pub struct ZimmermannCase {
    /// The case's label.
    pub label: String,
    /// Pad stiffness, N/m.
    pub pad_stiffness: f64,
    /// Ballast stiffness, N/m.
    pub ballast_stiffness: f64,
    /// System stiffness C = 1/(1/c_pad + 1/c_ballast), N/m.
    pub system_stiffness: f64,
    /// The solution.
    pub result: Zimmermann,
    /// Ballast surface pressure S/(F/2), Pa, when a sleeper area is declared.
    pub pressure: Option<f64>,
    /// Table 1's column for these inputs.
    pub printed: Option<reference::Table1Column>,
    /// The deflection line w(x), x from −4 m to 4 m every 0.01 m: (m, mm).
    pub line: Vec<(f64, f64)>,
}

/// One DB 1993 case.
#[derive(Debug, Clone, PartialEq)]
pub struct Db1993Case {
    /// The case's label.
    pub label: String,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// n.
    pub n: f64,
    /// The estimate.
    pub result: Db1993Result,
    /// Table 41's (φ, DLF %) for these inputs.
    pub table41: Option<(f64, f64)>,
    /// Table 2's max Q, kN, for these inputs.
    pub table2: Option<f64>,
}

/// One speed of the limit-curve analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCurveRow {
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// The limit curve.
    pub limit: LimitCurveResult,
    /// DB 1993 for very good track, passenger.
    pub db1993: Db1993Result,
    /// The speed of §6.4's printed comparison (300 km/h).
    pub at_reference: bool,
}

/// One speed of the minimum-length analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct MinLengthRow {
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// The solver's result.
    pub result: MinLength,
    /// Table 6's (λ, minimum length) for these inputs.
    pub printed: Option<(f64, f64)>,
}

/// What a closed-form analysis computed.
#[derive(Debug, Clone, PartialEq)]
pub enum ClosedFormOutput {
    /// Zimmermann's beam on elastic foundation, one entry per case.
    Zimmermann {
        /// Rail EI, N·m².
        bending_stiffness: f64,
        /// The declared sleeper area matches Table 1's.
        area_matches: bool,
        /// The cases.
        cases: Vec<ZimmermannCase>,
    },
    /// DB 1993, one entry per case, and the dissertation tables whose inputs some case has.
    Db1993 {
        /// The cases.
        cases: Vec<Db1993Case>,
        /// `Table 41`, `Table 2`, in the order first matched.
        cited: Vec<&'static str>,
    },
    /// The §6.4 limit curve at the declared speeds, and both curves over 60–300 km/h.
    LimitCurve {
        /// The declared speeds.
        rows: Vec<LimitCurveRow>,
        /// (km/h, max Q/Q) of the limit curve, 1 km/h steps.
        limit_curve: Vec<(f64, f64)>,
        /// (km/h, max Q/Q) of DB 1993, 1 km/h steps.
        db1993_curve: Vec<(f64, f64)>,
        /// (km/h, max Q/Q) at the declared speeds.
        declared: Vec<(f64, f64)>,
    },
    /// Minimum measurement length per speed.
    MinLength {
        /// The speeds.
        rows: Vec<MinLengthRow>,
    },
    /// λ = V/f per speed (rows) and frequency (columns): (λ m, Table 42's printed value).
    Wavelength {
        /// (speed km/h, cells per frequency).
        rows: Vec<WavelengthRow>,
    },
}

/// One speed of the wavelength table: (speed km/h, (λ m, Table 42's printed value) per
/// frequency).
pub type WavelengthRow = (f64, Vec<(f64, Option<f64>)>);

/// The closed-form stage of one `analysis` block.
pub struct ClosedFormStage {
    /// The analysis.
    pub analysis: ir::Analysis,
    /// The scenario that declares it (for the label only).
    pub scenario: String,
}

impl Stage<Exec> for ClosedFormStage {
    type Output = ClosedFormOutput;

    fn tag(&self) -> &'static str {
        "closed-form"
    }

    fn label(&self) -> String {
        format!("{} {}", self.scenario, self.analysis.name)
    }

    fn span(&self) -> Span {
        self.analysis.span
    }

    fn inputs(&self) -> Vec<StageId> {
        Vec::new()
    }

    fn key(&self, h: &mut StageHasher) {
        h.value(&self.analysis);
    }

    fn run(&self, _: &Outputs<'_>, ctx: &mut StageCtx) -> Result<ClosedFormOutput, ExecError> {
        run(&self.analysis, ctx)
    }

    fn estimate(&self, _: &super::estimate::Env) -> super::estimate::Estimate {
        super::estimate::small(&self.label(), self.analysis.span)
    }
}

/// Runs one closed-form analysis.
pub fn run(a: &ir::Analysis, ctx: &mut StageCtx) -> Result<ClosedFormOutput, ExecError> {
    ctx.settings(format!("closed_form.{}", a.name), &a.kind);
    match &a.kind {
        AnalysisKind::Zimmermann(z) => zimmermann_cases(z, a.span),
        AnalysisKind::Db1993(d) => db1993_cases(d),
        AnalysisKind::LimitCurve(l) => limit_curve(l, a.span),
        AnalysisKind::MinLength(m) => min_length(m, a.span),
        AnalysisKind::Wavelength(w) => wavelength(w, a.span),
    }
}

/// km/h of a speed in m/s.
fn kmh(v: f64) -> f64 {
    v * 3.6
}

/// Equal within a relative tolerance (inputs matched against the dissertation's).
fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1e-12)
}

fn zimmermann_cases(z: &ir::Zimmermann, span: Span) -> Result<ClosedFormOutput, ExecError> {
    let ei = z.rail.youngs_modulus * z.rail.second_moment;
    // The printed column applies only to the dissertation's inputs.
    let same_inputs = near(ei, reference::TABLE1_EI)
        && near(z.spacing, reference::TABLE1_SPACING)
        && near(z.wheel_load, reference::TABLE1_LOAD);
    let mut cases = Vec::new();
    for case in &z.cases {
        let c = series(case.pad_stiffness, case.ballast_stiffness);
        let r = zimmermann(ZimmermannInput {
            bending_stiffness: ei,
            spacing: z.spacing,
            support_stiffness: c,
            wheel_load: z.wheel_load,
        })
        .map_err(|e| ExecError::solver(case.span, "Zimmermann", e))?;
        check_finite(
            &[r.length, r.max_deflection, r.max_seat_load],
            "closed_form",
            "Zimmermann results",
            case.span,
        )?;
        let printed = reference::TABLE1
            .iter()
            .find(|p| {
                same_inputs
                    && near(case.pad_stiffness, p.pad_kn_mm * 1e6)
                    && near(case.ballast_stiffness, p.ballast_kn_mm * 1e6)
            })
            .copied();
        let line = (-400..=400)
            .map(|i| {
                let x = f64::from(i) * 0.01;
                (x, r.deflection(x) * 1e3)
            })
            .collect();
        cases.push(ZimmermannCase {
            label: case.label.clone(),
            pad_stiffness: case.pad_stiffness,
            ballast_stiffness: case.ballast_stiffness,
            system_stiffness: c,
            pressure: z.sleeper_area.map(|f| r.ballast_pressure(f / 2.0)),
            result: r,
            printed,
            line,
        });
    }
    if cases.is_empty() {
        return Err(ExecError::at(
            span,
            "closed_form",
            "the Zimmermann analysis has no case",
            "add at least one `case { pad_stiffness = … }`",
        ));
    }
    Ok(ClosedFormOutput::Zimmermann {
        bending_stiffness: ei,
        area_matches: z
            .sleeper_area
            .is_some_and(|f| near(f, reference::TABLE1_AREA)),
        cases,
    })
}

fn train_type(t: TrainKind) -> TrainType {
    match t {
        TrainKind::Passenger => TrainType::Passenger,
        TrainKind::Freight => TrainType::Freight,
    }
}

fn db1993_cases(d: &ir::Db1993) -> Result<ClosedFormOutput, ExecError> {
    let train = train_type(d.train);
    let passenger_t3 = train == TrainType::Passenger && near(d.t, 3.0);
    let mut cases = Vec::new();
    let mut cited = Vec::new();
    for case in &d.cases {
        let v = kmh(case.speed);
        let r = analytic::db1993(&DbInput {
            // Without a declared load the factors do not depend on Q; 1 N keeps the formula's domain.
            static_wheel_load_n: d.wheel_load.unwrap_or(1.0),
            speed_kmh: v,
            t: d.t,
            n: case.n,
            train,
        })
        .map_err(|e| ExecError::solver(case.span, "DB 1993", e))?;
        let t41 = reference::TABLE41
            .iter()
            .find(|p| passenger_t3 && near(v, p.1) && near(case.n, p.2));
        let t2 = reference::TABLE2.iter().find(|p| {
            passenger_t3
                && d.wheel_load.is_some_and(|q| near(q, p.0 * 1e3))
                && near(v, p.1)
                && near(case.n, p.2)
        });
        if t41.is_some() && !cited.contains(&"Table 41") {
            cited.push("Table 41");
        }
        if t2.is_some() && !cited.contains(&"Table 2") {
            cited.push("Table 2");
        }
        cases.push(Db1993Case {
            label: case.label.clone(),
            speed_kmh: v,
            n: case.n,
            result: r,
            table41: t41.map(|p| (p.3, p.4)),
            table2: t2.map(|p| p.3),
        });
    }
    Ok(ClosedFormOutput::Db1993 { cases, cited })
}

fn limit_curve(l: &ir::LimitCurve, span: Span) -> Result<ClosedFormOutput, ExecError> {
    let err = |e: analytic::AnalyticError| ExecError::solver(span, "§6.4 limit curve", e);
    let db = |v: f64| {
        analytic::db1993(&DbInput {
            static_wheel_load_n: 1.0,
            speed_kmh: v,
            t: analytic::T_99_7,
            n: analytic::TrackQuality::VeryGood.n(),
            train: TrainType::Passenger,
        })
    };
    let (v_ref, _, _) = reference::LIMIT_AT_300;
    let mut rows = Vec::new();
    for &speed in &l.speeds {
        let v = kmh(speed);
        rows.push(LimitCurveRow {
            speed_kmh: v,
            limit: analytic::limit_curve(l.wheel_load.unwrap_or(1.0), v).map_err(err)?,
            db1993: db(v).map_err(err)?,
            at_reference: near(v, v_ref),
        });
    }
    // Smooth curves over the whole range of validity, 1 km/h steps.
    let (mut limit_pts, mut db_pts) = (Vec::new(), Vec::new());
    for v in (analytic::LIMIT_CURVE_MIN_KMH as i32)..=(analytic::LIMIT_CURVE_MAX_KMH as i32) {
        let v = f64::from(v);
        limit_pts.push((
            v,
            analytic::limit_curve(1.0, v).map_err(err)?.dynamic_factor,
        ));
        db_pts.push((v, db(v).map_err(err)?.dynamic_factor));
    }
    let declared: Vec<(f64, f64)> = l
        .speeds
        .iter()
        .filter_map(|&s| {
            analytic::limit_curve(1.0, kmh(s))
                .ok()
                .map(|r| (kmh(s), r.dynamic_factor))
        })
        .collect();
    Ok(ClosedFormOutput::LimitCurve {
        rows,
        limit_curve: limit_pts,
        db1993_curve: db_pts,
        declared,
    })
}

fn min_length(m: &ir::MinLength, span: Span) -> Result<ClosedFormOutput, ExecError> {
    let params = MinLengthParams {
        frequency_hz: m.car_body_frequency,
        repeats: f64::from(m.repeats),
        rounding_m: m.round_down_to,
    };
    let table6 = near(m.car_body_frequency, 1.0) && m.repeats == 8 && near(m.round_down_to, 50.0);
    let mut rows = Vec::new();
    for &speed in &m.speeds {
        let r = minimum_measurement_length(speed, &params)
            .map_err(|e| ExecError::solver(span, "minimum measurement length", e))?;
        let v = kmh(speed);
        let printed = reference::TABLE6.iter().find(|p| table6 && near(v, p.0));
        rows.push(MinLengthRow {
            speed_kmh: v,
            result: r,
            printed: printed.map(|p| (p.1, p.2)),
        });
    }
    Ok(ClosedFormOutput::MinLength { rows })
}

fn wavelength(w: &ir::Wavelength, span: Span) -> Result<ClosedFormOutput, ExecError> {
    let mut rows = Vec::new();
    for &speed in &w.speeds {
        let v = kmh(speed);
        let mut cells = Vec::new();
        for &f in &w.frequencies {
            let l =
                excited_wavelength(speed, f).map_err(|e| ExecError::solver(span, "λ = V/f", e))?;
            let printed =
                reference::TABLE42
                    .iter()
                    .find(|p| near(f, p.0))
                    .and_then(|(_, values)| {
                        let i = reference::TABLE42_SPEEDS.iter().position(|s| near(v, *s))?;
                        values.get(i).copied()
                    });
            cells.push((l, printed));
        }
        rows.push((v, cells));
    }
    Ok(ClosedFormOutput::Wavelength { rows })
}
