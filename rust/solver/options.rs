//! What a run is asked for: the end time, tolerances, step limits, sampling, the initial
//! state and the method, each checked before the first step.

use crate::error::{finite, positive, ModelError};

#[derive(Debug, Clone)]
pub struct Options {
    pub t_end: f64,
    pub rtol: f64,
    pub atol: f64,
    pub max_step: f64,
    /// Output on a uniform grid of this rate [Hz]; `None`: at every step.
    pub sample_rate: Option<f64>,
    pub max_steps: usize,
    /// (node, angle, speed); nodes not given start at rest at 0 as far as the constraints allow.
    pub initial: Vec<(String, f64, f64)>,
    pub method: Method,
    /// The output groups a trajectory records (`Recorded::DEFAULT`: all but the energy
    /// ledger, unless told); `t`, the statistics and the events always.
    pub record: Recorded,
}

/// The integration method (docs/numerics.md compares them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// ESDIRK3(2)4L[2]SA: third order, three implicit stages.
    #[default]
    Esdirk32,
    /// ESDIRK4(3)6L[2]SA: fourth order, five implicit stages, fourth-order dense output.
    Esdirk43,
    /// Rodas5P: a fifth-order Rosenbrock method, eight linear stages with the exact Jacobian of
    /// each step's start, fourth-order dense output.
    Rodas5p,
}

impl Method {
    pub const NAMES: [&'static str; 3] = ["esdirk32", "esdirk43", "rodas5p"];

    pub fn name(self) -> &'static str {
        match self {
            Method::Esdirk32 => Self::NAMES[0],
            Method::Esdirk43 => Self::NAMES[1],
            Method::Rodas5p => Self::NAMES[2],
        }
    }
}

impl std::str::FromStr for Method {
    type Err = ModelError;

    fn from_str(name: &str) -> Result<Self, ModelError> {
        match name {
            "esdirk32" => Ok(Method::Esdirk32),
            "esdirk43" => Ok(Method::Esdirk43),
            "rodas5p" => Ok(Method::Rodas5p),
            _ => Err(ModelError::Invalid {
                element: "options".into(),
                parameter: "method".into(),
                reason: format!("{name:?} is not a method; known: {}", Self::NAMES.join(", ")),
            }),
        }
    }
}

/// The output groups a trajectory records. A group left out is not computed at all: with
/// angles and speeds only, a sample costs no force evaluation; the energy ledger's quadrature
/// runs only with `energy`. The stepping never reads them, so every recorded column is the
/// same bit for bit whatever else is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recorded {
    /// Node angles.
    pub angle: bool,
    /// Node speeds.
    pub speed: bool,
    /// Node accelerations (a force evaluation per sample).
    pub accel: bool,
    /// Damper wind-up, torque and torque-limiter slip.
    pub dampers: bool,
    /// Friction couplings' states and torques.
    pub friction: bool,
    /// The sources' torque on each node.
    pub source_torque: bool,
    /// Every element's torque (`System::torques`), constraint reactions included.
    pub torques: bool,
    /// The energy ledger.
    pub energy: bool,
}

impl Recorded {
    pub const ALL: Recorded = Recorded { angle: true, speed: true, accel: true, dampers: true, friction: true, source_torque: true, torques: true, energy: true };
    pub const NONE: Recorded = Recorded { angle: false, speed: false, accel: false, dampers: false, friction: false, source_torque: false, torques: false, energy: false };
    /// What a run records unless told: every group but the energy ledger, which is a check on
    /// the integration (its quadrature costs three force evaluations a step and two energies a
    /// sample, 8 % of an engine start's work) and is recorded when asked for.
    pub const DEFAULT: Recorded = Recorded { energy: false, ..Recorded::ALL };
    /// The groups' names, as the spec's `outputs` lists them.
    pub const NAMES: [&'static str; 8] = ["angle", "speed", "accel", "dampers", "friction", "source_torque", "torques", "energy"];

    fn flags(&mut self) -> [&mut bool; 8] {
        [&mut self.angle, &mut self.speed, &mut self.accel, &mut self.dampers, &mut self.friction, &mut self.source_torque, &mut self.torques, &mut self.energy]
    }

    /// The groups named, each at most once.
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self, ModelError> {
        let mut r = Recorded::NONE;
        for name in names {
            let name = name.as_ref();
            let refuse = |why: &str| ModelError::Invalid { element: "options".into(), parameter: "outputs".into(), reason: format!("{name:?} {why}; known: {}", Self::NAMES.join(", ")) };
            let i = Self::NAMES.iter().position(|n| *n == name).ok_or_else(|| refuse("is not an output group"))?;
            let flag = r.flags().into_iter().nth(i).expect("one flag per name");
            if *flag {
                return Err(refuse("is named twice"));
            }
            *flag = true;
        }
        Ok(r)
    }

    /// The names of the groups recorded, in `NAMES` order.
    pub fn names(self) -> Vec<&'static str> {
        let mut r = self;
        Self::NAMES.into_iter().zip(r.flags()).filter(|(_, on)| **on).map(|(n, _)| n).collect()
    }
}

impl Default for Recorded {
    fn default() -> Self {
        Recorded::DEFAULT
    }
}

impl Default for Options {
    fn default() -> Self {
        Options {
            t_end: 1.0,
            rtol: 1e-6,
            atol: 1e-9,
            max_step: f64::INFINITY,
            sample_rate: None,
            max_steps: 1_000_000,
            initial: Vec::new(),
            method: Method::default(),
            record: Recorded::DEFAULT,
        }
    }
}

impl Options {
    pub(crate) fn validate(&self) -> Result<(), ModelError> {
        positive("options", "t_end", self.t_end)?;
        positive("options", "rtol", self.rtol)?;
        positive("options", "atol", self.atol)?;
        if self.rtol >= 1.0 {
            return Err(ModelError::InvalidValue { element: "options".into(), parameter: "rtol".into(), value: self.rtol, reason: "must be below 1" });
        }
        if !(self.max_step > 0.0) {
            return Err(ModelError::InvalidValue { element: "options".into(), parameter: "max_step".into(), value: self.max_step, reason: "must be positive" });
        }
        if let Some(r) = self.sample_rate {
            positive("options", "sample_rate", r)?;
        }
        if self.max_steps == 0 {
            return Err(ModelError::InvalidValue { element: "options".into(), parameter: "max_steps".into(), value: 0.0, reason: "must be at least 1" });
        }
        for (node, a, v) in &self.initial {
            finite(&format!("initial[{node:?}]"), "angle", *a)?;
            finite(&format!("initial[{node:?}]"), "speed", *v)?;
        }
        Ok(())
    }
}
