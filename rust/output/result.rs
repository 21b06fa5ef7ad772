//! What a simulation returns: columnar samples, the event log, solver statistics
//! and the energy ledger. Matrices are row-major, one row per sample.

use thiserror::Error;

use crate::solver::options::Recorded;

/// A name a trajectory does not know, with the names it does.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("no {kind} named {name:?}; known: {known:?}")]
pub struct UnknownName {
    pub kind: &'static str,
    pub name: String,
    pub known: Vec<String>,
}

/// A discrete change of state: a friction coupling sticking or slipping, a damper
/// crossing a stage or window boundary, a free-play plate taking up contact.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub t: f64,
    pub element: String,
    pub before: String,
    pub after: String,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    pub steps: usize,
    pub rejected_steps: usize,
    pub rhs_evaluations: usize,
    pub jacobian_evaluations: usize,
    pub factorizations: usize,
    pub newton_iterations: usize,
    pub events: usize,
    pub wall_time: f64,
}

/// Energy ledger at each sample [J]. `residual` = kinetic + potential − initial
/// − source work + viscous + friction dissipation: zero but for integration error.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Energy {
    pub kinetic: Vec<f64>,
    pub potential: Vec<f64>,
    pub viscous: Vec<f64>,
    pub friction: Vec<f64>,
    pub source: Vec<f64>,
    pub residual: Vec<f64>,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    pub node_names: Vec<String>,
    pub damper_names: Vec<String>,
    pub friction_names: Vec<String>,
    pub t: Vec<f64>,
    pub angle: Vec<f64>,
    pub speed: Vec<f64>,
    pub accel: Vec<f64>,
    pub damper_angle: Vec<f64>,
    pub damper_torque: Vec<f64>,
    pub limiter_slip: Vec<f64>,
    /// 0 stuck, 1 slipping forward, −1 slipping backward.
    pub friction_state: Vec<i8>,
    /// Torque each coupling transmits from its first side to its second.
    pub friction_torque: Vec<f64>,
    /// Torque the sources put on each node (row-major, one column per node).
    pub source_torque: Vec<f64>,
    /// Shafts, gears, planetary sets, clutches and dampers in the model's order.
    pub torque_names: Vec<String>,
    /// The output groups recorded; the columns of the others are empty.
    pub recorded: Recorded,
    /// Torque each element carries (docs/conventions.md gives each one's sign).
    pub torque: Vec<f64>,
    pub events: Vec<Event>,
    pub stats: Stats,
    pub energy: Energy,
}

impl Trajectory {
    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    fn column(&self, data: &[f64], width: usize, k: usize) -> Vec<f64> {
        data.iter().skip(k).step_by(width.max(1)).copied().collect()
    }
    fn find(kind: &'static str, names: &[String], name: &str) -> Result<usize, UnknownName> {
        names.iter().position(|n| n == name).ok_or_else(|| UnknownName { kind, name: name.into(), known: names.to_vec() })
    }
    /// Angle history of a node (copies; the Python edge hands over the matrices).
    pub fn angle_of(&self, name: &str) -> Result<Vec<f64>, UnknownName> {
        Ok(self.column(&self.angle, self.node_names.len(), Self::find("node", &self.node_names, name)?))
    }
    pub fn speed_of(&self, name: &str) -> Result<Vec<f64>, UnknownName> {
        Ok(self.column(&self.speed, self.node_names.len(), Self::find("node", &self.node_names, name)?))
    }
    pub fn accel_of(&self, name: &str) -> Result<Vec<f64>, UnknownName> {
        Ok(self.column(&self.accel, self.node_names.len(), Self::find("node", &self.node_names, name)?))
    }
    pub fn source_torque_of(&self, name: &str) -> Result<Vec<f64>, UnknownName> {
        Ok(self.column(&self.source_torque, self.node_names.len(), Self::find("node", &self.node_names, name)?))
    }
    pub fn damper_angle_of(&self, name: &str) -> Result<Vec<f64>, UnknownName> {
        Ok(self.column(&self.damper_angle, self.damper_names.len(), Self::find("damper", &self.damper_names, name)?))
    }
    pub fn damper_torque_of(&self, name: &str) -> Result<Vec<f64>, UnknownName> {
        Ok(self.column(&self.damper_torque, self.damper_names.len(), Self::find("damper", &self.damper_names, name)?))
    }
    /// Torque history of a shaft, gear, planetary set, clutch or damper.
    pub fn torque_of(&self, name: &str) -> Result<Vec<f64>, UnknownName> {
        Ok(self.column(&self.torque, self.torque_names.len(), Self::find("element", &self.torque_names, name)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_name_is_an_error_listing_the_known_ones() {
        let tr = Trajectory { node_names: vec!["engine".into()], t: vec![0.0], speed: vec![1.0], ..Default::default() };
        assert_eq!(tr.speed_of("engine").unwrap(), vec![1.0]);
        let e = tr.speed_of("engien").unwrap_err();
        assert_eq!(e.to_string(), r#"no node named "engien"; known: ["engine"]"#);
        assert!(tr.damper_angle_of("d").is_err() && tr.torque_of("shaft0").is_err());
    }
}
