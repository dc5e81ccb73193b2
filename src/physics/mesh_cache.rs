//! A process-wide cache of mesh tables. Building a `Mesh` (rigid contact analysis and
//! Weber–Banaschek compliances) is the costly part of an initialization, and the tables are a
//! function of the parameters only: instances with the same table parameters share one
//! read-only `Arc<Mesh>`, and a restored FMU state gets its tables from here instead of
//! carrying them (docs/NUMERICS.md, "Shared mesh tables").
//!
//! The key is the parameter set with every parameter that does not enter the tables set to a
//! fixed value (inertias, damping, start values, tolerance, F_nom), so two parameter sets
//! share tables exactly when they would build identical ones. The cache holds at most
//! `CAPACITY` entries; the least recently used is dropped first.

use super::mesh::Mesh;
use super::params::{ModelParams, ParamError};
use std::sync::{Arc, Mutex};

/// Most mesh tables kept at once (about 0.2 MB each for the locomotive case).
pub const CAPACITY: usize = 8;

/// Entries, most recently used last.
static CACHE: Mutex<Vec<(ModelParams, Arc<Mesh>)>> = Mutex::new(Vec::new());

/// The parameters that determine the mesh tables: `p` with all others set to their defaults.
pub fn table_key(p: &ModelParams) -> ModelParams {
    let d = ModelParams::default();
    ModelParams {
        j1: d.j1,
        j2: d.j2,
        zeta: d.zeta,
        damping_constant: d.damping_constant,
        k_pair: d.k_pair,
        phi1_start: d.phi1_start,
        w1_start: d.w1_start,
        tol: d.tol,
        f_nom: d.f_nom,
        ..p.clone()
    }
}

fn lock() -> std::sync::MutexGuard<'static, Vec<(ModelParams, Arc<Mesh>)>> {
    // A panic while the lock was held leaves a consistent vector (entries are only pushed or
    // moved whole), so a poisoned lock is still usable.
    CACHE.lock().unwrap_or_else(|e| e.into_inner())
}

/// The cached tables of `key`, if any, marked as the most recently used.
fn take_cached(c: &mut Vec<(ModelParams, Arc<Mesh>)>, key: &ModelParams) -> Option<Arc<Mesh>> {
    let i = c.iter().position(|(k, _)| k == key)?;
    let entry = c.remove(i);
    let mesh = entry.1.clone();
    c.push(entry);
    Some(mesh)
}

/// The mesh tables for validated parameters `p`, shared with every other user of the same
/// table parameters; built (outside the lock) when not cached. Invalid parameters give the
/// `ParamError` of `Mesh::new` (every parameter is validated, also those not in the key).
pub fn mesh_for(p: &ModelParams) -> Result<Arc<Mesh>, ParamError> {
    p.validate()?;
    let key = table_key(p);
    if let Some(mesh) = take_cached(&mut lock(), &key) {
        return Ok(mesh);
    }
    let built = Arc::new(Mesh::new(p)?);
    let mut c = lock();
    // Another thread may have built the same tables meanwhile: share theirs.
    if let Some(mesh) = take_cached(&mut c, &key) {
        return Ok(mesh);
    }
    if c.len() >= CAPACITY {
        c.remove(0);
    }
    c.push((key, built.clone()));
    Ok(built)
}

/// Drops every cached table (tables still used by a simulation live on in it). The shared
/// library calls this when it is unloaded, so that no table outlives the library's code.
pub fn clear() {
    let old = std::mem::take(&mut *lock());
    drop(old);
}

/// Number of mesh tables cached now.
pub fn cached_count() -> usize {
    lock().len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_table_parameters_share_one_mesh_and_others_do_not() {
        let a = ModelParams {
            c_prime: 13.3e9,
            stiffness_model: super::super::params::StiffnessModel::Constant,
            ..Default::default()
        };
        let m1 = mesh_for(&a).unwrap();
        // Parameters that do not enter the tables do not matter.
        let b = ModelParams {
            j1: 3.0,
            zeta: 0.02,
            tol: 1e-6,
            f_nom: 1e5,
            ..a.clone()
        };
        let m2 = mesh_for(&b).unwrap();
        assert!(Arc::ptr_eq(&m1, &m2));
        // A table parameter does.
        let c = ModelParams {
            c_prime: 14e9,
            ..a.clone()
        };
        let m3 = mesh_for(&c).unwrap();
        assert!(!Arc::ptr_eq(&m1, &m3));
        assert_eq!(m3.c_single_max, 14e9);
        assert!(cached_count() <= CAPACITY);
    }

    #[test]
    fn invalid_parameters_are_refused_by_name() {
        let p = ModelParams {
            zeta: f64::NAN,
            ..Default::default()
        };
        assert_eq!(mesh_for(&p).unwrap_err().parameter, "zeta");
    }

    #[test]
    fn least_recently_used_entry_is_dropped() {
        let base = ModelParams {
            stiffness_model: super::super::params::StiffnessModel::Constant,
            ..Default::default()
        };
        let keep = ModelParams {
            c_prime: 11.1e9,
            ..base.clone()
        };
        let first = mesh_for(&keep).unwrap();
        for i in 0..CAPACITY + 2 {
            // Touch `keep` every time: it stays the most recently used one.
            assert!(Arc::ptr_eq(&first, &mesh_for(&keep).unwrap()));
            let other = ModelParams {
                c_prime: 12e9 + 1e7 * i as f64,
                ..base.clone()
            };
            mesh_for(&other).unwrap();
            assert!(cached_count() <= CAPACITY);
        }
        assert!(Arc::ptr_eq(&first, &mesh_for(&keep).unwrap()));
    }
}
