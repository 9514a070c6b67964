//! Plain model structs of the static track model: a rail (beam) on discrete rail seats, each
//! seat a chain of spring–damper layers with optional masses. SI units throughout
//! (m, kg, s, N, Pa). Every struct has `validate()`.

use crate::error::{non_negative, positive, FemError, FemResult};
use serde::{Deserialize, Serialize};

/// Rail cross-section and material (one rail).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rail {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Second moment of area about the horizontal axis, I (m⁴).
    pub second_moment: f64,
    /// Mass per unit length (kg/m).
    pub mass_per_length: f64,
    /// Cross-section area (m²); used for the Timoshenko shear stiffness and rotary inertia.
    pub area: f64,
    /// Shear modulus G (Pa); used by the Timoshenko element only.
    pub shear_modulus: f64,
    /// Timoshenko shear coefficient κ (dimensionless, 0 < κ ≤ 1).
    pub shear_coefficient: f64,
}

impl Rail {
    /// The dissertation's rail: 60E2 properties with I = 3038 cm⁴ (THESIS.md Table 1 notes),
    /// E = 210 000 N/mm², 60.21 kg/m, A = 76.70 cm². G = E/(2(1+0.3)) for steel; κ = 0.4 is a
    /// common shear coefficient for a flat-bottom rail in vertical bending (web-dominated
    /// shear area; an assumption, only used by the Timoshenko option).
    pub fn r60e2() -> Rail {
        Rail {
            youngs_modulus: 210.0e9,
            second_moment: 3038.0e-8,
            mass_per_length: 60.21,
            area: 76.70e-4,
            shear_modulus: 210.0e9 / 2.6,
            shear_coefficient: 0.4,
        }
    }

    /// Bending stiffness E·I (N·m²).
    pub fn bending_stiffness(&self) -> f64 {
        self.youngs_modulus * self.second_moment
    }

    /// Checks every property is finite and positive (κ ≤ 1).
    pub fn validate(&self) -> FemResult<()> {
        let fields: [(&'static str, f64); 6] = [
            ("youngs_modulus", self.youngs_modulus),
            ("second_moment", self.second_moment),
            ("mass_per_length", self.mass_per_length),
            ("area", self.area),
            ("shear_modulus", self.shear_modulus),
            ("shear_coefficient", self.shear_coefficient),
        ];
        for (field, value) in fields {
            if !positive(value) {
                return Err(FemError::Rail {
                    field,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        if self.shear_coefficient > 1.0 {
            return Err(FemError::Rail {
                field: "shear_coefficient",
                value: self.shear_coefficient,
                reason: "must be <= 1",
            });
        }
        Ok(())
    }
}

impl Default for Rail {
    /// [`Rail::r60e2`].
    fn default() -> Self {
        Rail::r60e2()
    }
}

/// One elastic layer: a linear spring with a parallel viscous damper (Kelvin–Voigt).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpringDamper {
    /// Stiffness (N/m), > 0.
    pub stiffness: f64,
    /// Viscous damping (N·s/m), ≥ 0.
    pub damping: f64,
}

impl SpringDamper {
    /// A spring without damper.
    pub fn spring(stiffness: f64) -> SpringDamper {
        SpringDamper {
            stiffness,
            damping: 0.0,
        }
    }

    /// A layer spring from a Young's modulus acting on an area over a thickness,
    /// k = E·A/h, as the dissertation's ANSYS volume elements do (ballast: h = 0.30 m,
    /// B70 half-sleeper area A = 0.273 m²; see [`BALLAST_THICKNESS`], [`B70_HALF_AREA`]).
    pub fn from_modulus(youngs_modulus: f64, area: f64, thickness: f64) -> SpringDamper {
        SpringDamper::spring(youngs_modulus * area / thickness)
    }

    /// The Young's modulus implied by this spring over `area` and `thickness`, E = k·h/A.
    pub fn implied_modulus(&self, area: f64, thickness: f64) -> f64 {
        self.stiffness * thickness / area
    }

    /// Checks stiffness > 0 and damping ≥ 0 (both finite); `what` names the layer.
    pub fn validate(&self, what: &str) -> Result<(), String> {
        if !positive(self.stiffness) {
            return Err(format!(
                "{what} stiffness {} N/m must be finite and > 0",
                self.stiffness
            ));
        }
        if !non_negative(self.damping) {
            return Err(format!(
                "{what} damping {} N·s/m must be finite and >= 0",
                self.damping
            ));
        }
        Ok(())
    }
}

/// Ballast thickness of the dissertation's FEM model (§5.2.1): 30 cm.
pub const BALLAST_THICKNESS: f64 = 0.30;
/// Contact area of half a B70 sleeper (one rail): 546 000 mm² / 2 (THESIS.md Table 1 notes).
pub const B70_HALF_AREA: f64 = 0.273;
/// Mass of half a B70 sleeper, per rail (kg). A B70 weighs about 300 kg; an assumption used as
/// the default, since the dissertation's static model does not need it.
pub const B70_HALF_MASS: f64 = 150.0;
/// Assumed static stiffness of the Vossloh Zw700 pad of sections 3/4 (N/m). The dissertation
/// does not give it; Zw700 is a stiff pad, so the dissertation's own "stiff pad" value of
/// Table 1 (500 kN/mm) is used. It is a parameter everywhere it matters.
pub const ZW700_PAD_STIFFNESS: f64 = 500.0e6;

/// The layer chain under one rail seat (per rail): rail → pad → sleeper mass → optional under
/// sleeper pad → ballast → optional ballast mass → optional sub-ballast mat → optional
/// subgrade → fixed ground. Springs in series without a mass between them are combined when
/// assembled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SeatSupport {
    /// Rail pad (fastening) between rail and sleeper.
    pub pad: SpringDamper,
    /// Sleeper mass carried by this rail (kg, ≥ 0; 0 = massless, the pad is then combined in
    /// series with the layers below).
    pub sleeper_mass: f64,
    /// Optional under sleeper pad (between sleeper and ballast).
    pub under_sleeper_pad: Option<SpringDamper>,
    /// Ballast spring (for the dissertation's model "ballast + substructure").
    pub ballast: SpringDamper,
    /// Participating ballast mass (kg, ≥ 0; 0 = massless ballast).
    pub ballast_mass: f64,
    /// Optional sub-ballast mat below the ballast.
    pub sub_ballast_mat: Option<SpringDamper>,
    /// Optional subgrade spring at the bottom of the chain (none = ballast on rigid ground).
    pub subgrade: Option<SpringDamper>,
}

impl SeatSupport {
    /// The dissertation's ballasted seat (§5.2.1): pad of `pad_stiffness` (N/m), B70 half
    /// sleeper, ballast + substructure as one 30 cm layer of Young's modulus
    /// `ballast_modulus` (Pa) under the half-sleeper area. No dampers (the static model has
    /// none).
    pub fn dissertation_ballasted(pad_stiffness: f64, ballast_modulus: f64) -> SeatSupport {
        SeatSupport {
            pad: SpringDamper::spring(pad_stiffness),
            sleeper_mass: B70_HALF_MASS,
            under_sleeper_pad: None,
            ballast: SpringDamper::from_modulus(ballast_modulus, B70_HALF_AREA, BALLAST_THICKNESS),
            ballast_mass: 0.0,
            sub_ballast_mat: None,
            subgrade: None,
        }
    }

    /// A seat with only a pad and a ballast spring of the given stiffnesses (N/m), massless.
    /// Used for the Zimmermann checks (pad + ballast in series = system stiffness C).
    pub fn two_springs(pad_stiffness: f64, ballast_stiffness: f64) -> SeatSupport {
        SeatSupport {
            pad: SpringDamper::spring(pad_stiffness),
            sleeper_mass: 0.0,
            under_sleeper_pad: None,
            ballast: SpringDamper::spring(ballast_stiffness),
            ballast_mass: 0.0,
            sub_ballast_mat: None,
            subgrade: None,
        }
    }

    /// Static stiffness of every layer below the pad in series (N/m).
    pub fn below_pad_stiffness(&self) -> f64 {
        let mut compliance = 1.0 / self.ballast.stiffness;
        for layer in [self.under_sleeper_pad, self.sub_ballast_mat, self.subgrade]
            .into_iter()
            .flatten()
        {
            compliance += 1.0 / layer.stiffness;
        }
        1.0 / compliance
    }

    /// Static stiffness of the whole seat, pad included (N/m): the system stiffness C of
    /// Zimmermann's theory for this seat.
    pub fn total_stiffness(&self) -> f64 {
        1.0 / (1.0 / self.pad.stiffness + 1.0 / self.below_pad_stiffness())
    }

    /// Checks every layer and mass; errors name the layer.
    pub fn validate(&self) -> Result<(), String> {
        self.pad.validate("pad")?;
        self.ballast.validate("ballast")?;
        if let Some(l) = &self.under_sleeper_pad {
            l.validate("under sleeper pad")?;
        }
        if let Some(l) = &self.sub_ballast_mat {
            l.validate("sub-ballast mat")?;
        }
        if let Some(l) = &self.subgrade {
            l.validate("subgrade")?;
        }
        if !non_negative(self.sleeper_mass) {
            return Err(format!(
                "sleeper mass {} kg must be finite and >= 0",
                self.sleeper_mass
            ));
        }
        if !non_negative(self.ballast_mass) {
            return Err(format!(
                "ballast mass {} kg must be finite and >= 0",
                self.ballast_mass
            ));
        }
        Ok(())
    }
}

/// A straight track section (one rail) on discrete seats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// Rail properties.
    pub rail: Rail,
    /// Seat positions along the rail (m), strictly increasing; spacing may vary.
    pub seat_x: Vec<f64>,
    /// One support per seat, same length as `seat_x`.
    pub supports: Vec<SeatSupport>,
    /// Free rail beyond each end seat (m, ≥ 0).
    pub overhang: f64,
}

impl Track {
    /// `n_seats` equal seats at `spacing` (m), the first at x = 0.
    pub fn uniform(
        rail: Rail,
        support: SeatSupport,
        spacing: f64,
        n_seats: usize,
        overhang: f64,
    ) -> FemResult<Track> {
        let track = Track {
            rail,
            seat_x: (0..n_seats).map(|i| i as f64 * spacing).collect(),
            supports: vec![support; n_seats],
            overhang,
        };
        track.validate()?;
        Ok(track)
    }

    /// A measured section of `core.len()` seats at `spacing`, extended by `n_boundary`
    /// seats of `boundary` support at each end (the dissertation: 75 variable + 10 assumed
    /// seats at each end). Core seat `i` is track seat `n_boundary + i`; the first core seat
    /// sits at x = 0, so boundary seats have negative x on the left.
    pub fn with_boundary_seats(
        rail: Rail,
        spacing: f64,
        core: Vec<SeatSupport>,
        n_boundary: usize,
        boundary: SeatSupport,
        overhang: f64,
    ) -> FemResult<Track> {
        let n = core.len() + 2 * n_boundary;
        let seat_x = (0..n)
            .map(|i| (i as f64 - n_boundary as f64) * spacing)
            .collect();
        let mut supports = Vec::with_capacity(n);
        supports.extend(std::iter::repeat_n(boundary, n_boundary));
        supports.extend(core);
        supports.extend(std::iter::repeat_n(boundary, n_boundary));
        let track = Track {
            rail,
            seat_x,
            supports,
            overhang,
        };
        track.validate()?;
        Ok(track)
    }

    /// Number of seats.
    pub fn n_seats(&self) -> usize {
        self.seat_x.len()
    }

    /// x of the rail's left end (m).
    pub fn start(&self) -> f64 {
        self.seat_x.first().copied().unwrap_or(0.0) - self.overhang
    }

    /// x of the rail's right end (m).
    pub fn end(&self) -> f64 {
        self.seat_x.last().copied().unwrap_or(0.0) + self.overhang
    }

    /// Checks the rail, every seat (errors name the seat index), spacing and overhang.
    pub fn validate(&self) -> FemResult<()> {
        self.rail.validate()?;
        if self.seat_x.len() != self.supports.len() {
            return Err(FemError::Track(format!(
                "{} seat positions but {} supports",
                self.seat_x.len(),
                self.supports.len()
            )));
        }
        if self.seat_x.len() < 2 {
            return Err(FemError::Track(format!(
                "needs at least 2 seats, got {}",
                self.seat_x.len()
            )));
        }
        if !non_negative(self.overhang) {
            return Err(FemError::Track(format!(
                "overhang {} m must be finite and >= 0",
                self.overhang
            )));
        }
        for (seat, &x) in self.seat_x.iter().enumerate() {
            if !x.is_finite() {
                return Err(FemError::Seat {
                    seat,
                    what: format!("position {x} m is not finite"),
                });
            }
            if seat > 0 {
                let spacing = x - self.seat_x[seat - 1];
                if spacing.is_nan() || spacing <= 0.0 {
                    return Err(FemError::Seat {
                        seat,
                        what: format!(
                            "spacing to seat {} is {spacing} m; positions must strictly increase",
                            seat - 1
                        ),
                    });
                }
            }
        }
        for (seat, support) in self.supports.iter().enumerate() {
            support
                .validate()
                .map_err(|what| FemError::Seat { seat, what })?;
        }
        Ok(())
    }
}

/// Beam theory of the rail elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum BeamTheory {
    /// Euler–Bernoulli (Hermite cubic) elements.
    #[default]
    EulerBernoulli,
    /// Timoshenko elements with interdependent interpolation (shear-locking free).
    Timoshenko,
}

/// Discretisation of the rail.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mesh {
    /// Beam elements between two neighbouring seats (≥ 1). The overhangs use elements of
    /// about the same length as the adjacent bay's.
    pub elements_per_bay: usize,
    /// Beam theory of the rail elements.
    pub theory: BeamTheory,
}

impl Default for Mesh {
    /// 4 Euler–Bernoulli elements per bay: nodal deflections of Hermite elements are exact
    /// for point loads and discrete springs; 4 puts nodes at bay quarter points for output.
    fn default() -> Self {
        Mesh {
            elements_per_bay: 4,
            theory: BeamTheory::EulerBernoulli,
        }
    }
}

/// Upper bound on elements per bay (guards against accidental huge meshes).
pub const MAX_ELEMENTS_PER_BAY: usize = 1024;

impl Mesh {
    /// Checks 1 ≤ elements_per_bay ≤ [`MAX_ELEMENTS_PER_BAY`].
    pub fn validate(&self) -> FemResult<()> {
        if self.elements_per_bay == 0 || self.elements_per_bay > MAX_ELEMENTS_PER_BAY {
            return Err(FemError::Mesh(format!(
                "elements_per_bay = {} must be in 1..={MAX_ELEMENTS_PER_BAY}",
                self.elements_per_bay
            )));
        }
        Ok(())
    }
}
