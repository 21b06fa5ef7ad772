//! The tabulated cycles of the last few parameter sets, shared: a sweep that varies anything
//! but the engine's cycle parameters (the damper, the load, the governor) builds its engine
//! once per distinct cycle, not once per case. The key is the exact bits of every input of
//! the tabulation ([`CycleInputs`]), so a hit gives the very table a fresh tabulation would.

use std::sync::Mutex;

use super::cycle::{tabulate, Cycle, CycleInputs};

/// How many parameter sets the memo keeps (each about 0.4 MB at the preset's table step).
pub(super) const BOUND: usize = 4;

/// The bounded memo: most recently used last, the oldest evicted beyond [`BOUND`].
pub(super) struct CycleMemo {
    slots: Mutex<Vec<(CycleInputs, Cycle)>>,
}

/// The process's memo, shared by every engine built (and by rayon's threads).
pub(super) static CYCLES: CycleMemo = CycleMemo::new();

impl CycleMemo {
    pub(super) const fn new() -> Self {
        CycleMemo { slots: Mutex::new(Vec::new()) }
    }

    /// The cycle of `inputs`: the memo's if it holds it, else tabulated (outside the lock, so
    /// threads building different engines do not wait for each other) and remembered. A
    /// poisoned lock only costs the sharing: the cycle is then tabulated and not kept.
    pub(super) fn cycle(&self, inputs: CycleInputs) -> Cycle {
        if let Some(hit) = self.find(&inputs) {
            return hit;
        }
        let fresh = tabulate(&inputs);
        let Ok(mut slots) = self.slots.lock() else { return fresh };
        // Another thread may have tabulated the same inputs meanwhile: share its table.
        if let Some(i) = slots.iter().position(|(k, _)| *k == inputs) {
            return slots[i].1.clone();
        }
        if slots.len() == BOUND {
            slots.remove(0);
        }
        slots.push((inputs, fresh.clone()));
        fresh
    }

    /// A held cycle, moved to the most recently used place.
    fn find(&self, inputs: &CycleInputs) -> Option<Cycle> {
        let mut slots = self.slots.lock().ok()?;
        let i = slots.iter().position(|(k, _)| k == inputs)?;
        let slot = slots.remove(i);
        let hit = slot.1.clone();
        slots.push(slot);
        Some(hit)
    }

    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.slots.lock().map_or(0, |s| s.len())
    }
}

#[cfg(test)]
mod tests {
    use super::{CycleMemo, BOUND};
    use crate::sources::engine::cycle::{tabulate, Cycle, CycleInputs};
    use crate::sources::engine::{EngineParams, FourStrokeEngine};
    use crate::sources::{NodeState, TorqueSource};

    fn inputs(p: &EngineParams) -> CycleInputs {
        CycleInputs::of(p)
    }

    /// Every input of the tabulation, each moved by one ulp (cylinders by one).
    fn one_bit_apart(p: &EngineParams) -> Vec<(&'static str, EngineParams)> {
        let up = |x: f64| f64::from_bits(x.to_bits() + 1);
        let mut v: Vec<(&'static str, EngineParams)> = Vec::new();
        macro_rules! bump {
            ($($f:ident),*) => {$(v.push((stringify!($f), EngineParams { $f: up(p.$f), ..p.clone() }));)*};
        }
        bump!(
            bore,
            stroke,
            conrod,
            compression_ratio,
            reciprocating_mass,
            intake_pressure,
            exhaust_pressure,
            crankcase_pressure,
            polytropic_compression,
            polytropic_expansion,
            wiebe_a,
            wiebe_m,
            combustion_start,
            combustion_duration
        );
        v.push(("cylinders", EngineParams { cylinders: 3, firing_order: vec![1, 3, 2], ..p.clone() }));
        v
    }

    #[test]
    fn equal_parameters_share_one_table_and_one_bit_apart_do_not() {
        let memo = CycleMemo::new();
        let p = EngineParams::diesel_2p3();
        let a = FourStrokeEngine::build("engine", p.clone(), &memo).unwrap();
        // What the cycle does not read (load, governor, friction, ignition) shares the table.
        let q = EngineParams { load: 0.7, governor: None, friction_const: 3.0, ignition_speed: 50.0, ..p.clone() };
        let b = FourStrokeEngine::build("engine", q, &memo).unwrap();
        assert!(a.cycle().shares_tables_with(b.cycle()));
        assert!(a.cycle().shares_tables_with(a.clone().cycle()), "a cloned engine shares its table");
        for (name, other) in one_bit_apart(&p) {
            assert!(inputs(&other) != inputs(&p), "{name}: the key must see it");
            let c = FourStrokeEngine::build("engine", other, &memo).unwrap();
            assert!(!a.cycle().shares_tables_with(c.cycle()), "{name} one bit apart shares the table");
            assert!(memo.len() <= BOUND);
        }
        assert_eq!(memo.len(), BOUND, "the memo keeps the last {BOUND}, no more");
    }

    #[test]
    fn the_memo_keeps_the_most_recently_used() {
        let memo = CycleMemo::new();
        let p = EngineParams::diesel_2p3();
        let sets: Vec<CycleInputs> = one_bit_apart(&p).iter().map(|(_, q)| inputs(q)).take(BOUND + 1).collect();
        let held: Vec<_> = sets[..BOUND].iter().map(|&k| memo.cycle(k)).collect();
        assert!(held[0].shares_tables_with(&memo.cycle(sets[0]))); // the first, now the most recent
        memo.cycle(sets[BOUND]); // evicts the second
        assert_eq!(memo.len(), BOUND);
        assert!(held[0].shares_tables_with(&memo.cycle(sets[0])), "the recently used is kept");
        assert!(!held[1].shares_tables_with(&memo.cycle(sets[1])), "the least recently used was evicted");
        assert!(held[3].shares_tables_with(&memo.cycle(sets[3])));
        assert!(!held[2].shares_tables_with(&memo.cycle(sets[2])), "evicted by the second's return");
        assert_eq!(memo.len(), BOUND);
    }

    #[test]
    fn a_poisoned_memo_still_gives_the_cycle() {
        let memo = CycleMemo::new();
        let p = EngineParams::diesel_2p3();
        let held = memo.cycle(inputs(&p));
        let _ = std::panic::catch_unwind(|| {
            let _guard = memo.slots.lock().unwrap();
            panic!("poison the lock");
        });
        assert!(memo.slots.is_poisoned());
        let e = FourStrokeEngine::build("engine", p.clone(), &memo).unwrap();
        assert!(!held.shares_tables_with(e.cycle()), "tabulated afresh, not read from a poisoned memo");
        assert_eq!(e.cycle().bits(), tabulate(&inputs(&p)).bits());
    }

    /// A sweep over engines that repeats parameter sets (more of them than the memo holds):
    /// every engine's table and torque are bit for bit those of a fresh tabulation.
    #[test]
    fn a_sweep_of_engines_is_bit_for_bit_with_tabulating_fresh() {
        let memo = CycleMemo::new();
        let p = EngineParams::diesel_2p3();
        let mut sets = vec![p.clone()];
        sets.extend(one_bit_apart(&p).into_iter().map(|(_, q)| q).take(3));
        sets.push(EngineParams { cylinders: 6, firing_order: vec![1, 5, 3, 6, 2, 4], bore: 0.09, ..p.clone() });
        // The same cycle as the first set: another engine, one table.
        sets.push(EngineParams { load: 0.9, governor: None, ..p.clone() });
        let table_of = [0, 1, 2, 3, 4, 0];
        let mut last: Vec<Option<Cycle>> = vec![None; 5];
        let (mut hits, mut rebuilt) = (0, 0);
        for i in [0, 1, 0, 5, 2, 3, 4, 0, 1, 5, 4, 2, 3, 3, 0] {
            let shared = FourStrokeEngine::build("engine", sets[i].clone(), &memo).unwrap();
            let fresh = FourStrokeEngine::build("engine", sets[i].clone(), &CycleMemo::new()).unwrap();
            assert!(!shared.cycle().shares_tables_with(fresh.cycle()));
            assert_eq!(shared.cycle().bits(), fresh.cycle().bits(), "set {i}");
            for k in 0..400 {
                let x = NodeState::at(0.0317 * k as f64, 20.0 + k as f64);
                let z = [0.02, 90.0 + 0.1 * k as f64];
                let z = &z[2 - shared.n_states()..];
                assert_eq!(shared.torque(0.0, x, z).to_bits(), fresh.torque(0.0, x, z).to_bits());
                let (a, b) = (shared.torque_partials(0.0, x, z), fresh.torque_partials(0.0, x, z));
                assert_eq!((a.0.to_bits(), a.1.to_bits()), (b.0.to_bits(), b.1.to_bits()));
            }
            assert!(memo.len() <= BOUND);
            if let Some(prev) = last[table_of[i]].replace(shared.cycle().clone()) {
                if prev.shares_tables_with(shared.cycle()) { hits += 1 } else { rebuilt += 1 }
            }
        }
        // Hits and rebuilds after an eviction both happen in this sequence (bound 4).
        assert_eq!((hits, rebuilt), (7, 3));
    }

    #[test]
    fn threads_building_the_same_engine_share_one_table() {
        let memo = CycleMemo::new();
        let p = EngineParams::diesel_2p3();
        let cycles: Vec<_> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..4).map(|_| s.spawn(|| memo.cycle(inputs(&p)))).collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let held = memo.cycle(inputs(&p));
        assert!(cycles.iter().all(|c| c.shares_tables_with(&held)), "every thread got the memo's table");
        assert_eq!(memo.len(), 1, "one entry however many threads tabulated it");
    }
}
