//! Studies of the method itself rather than of the mixtures: where it fails (`stability`) and what
//! each modelling choice costs and buys (`tradeoff`), and whether a cheaper protocol reaches the
//! same prepared state (`equivalence`).

pub mod convergence;
pub mod deviations;
pub mod equivalence;
pub mod stability;
pub mod steps;
pub mod tradeoff;

/// A settled 2D alpha 2, P 50 % packing in a 24 mm box (449 disks, ~4 s): the packing the studies
/// perturb. Cached in `dir` like the race's scenes.
pub fn small_packing(dir: &std::path::Path, monitor: &dyn crate::protocol::Monitor) -> crate::error::Result<std::path::PathBuf> {
    let s = crate::scene::Scene::for_case(
        None,
        &crate::scene::CaseOptions { dim: Some(2), alpha: Some(2.0), p_percent: Some(50.0), box_mm: Some(24.0), kn: None, seed: None },
        "--",
    )?;
    prepared(&s, dir, monitor)
}

/// Whether `dir` holds a finished `prepare` of scene `s` (the cache key of every study: a changed
/// scene is run again). Scenes are compared as values, not as text: a file written before a field
/// existed reads with that field's default, which is the behaviour it was made with.
pub fn holds(dir: &std::path::Path, s: &crate::scene::Scene) -> bool {
    dir.join("summary.json").exists()
        && std::fs::read_to_string(dir.join("scene.toml")).ok().and_then(|t| crate::scene::Scene::from_toml(&t).ok()).as_ref() == Some(s)
}

/// `s` prepared into `dir` on the current rayon pool (all cores unless RAYON_NUM_THREADS says
/// otherwise), unless `dir` already holds it.
pub fn prepared(s: &crate::scene::Scene, dir: &std::path::Path, monitor: &dyn crate::protocol::Monitor) -> crate::error::Result<std::path::PathBuf> {
    if holds(dir, s) {
        return Ok(dir.to_path_buf());
    }
    let p = crate::protocol::prepare::prepare_on_current_pool(s, monitor)?;
    crate::io::write_prepared(dir, &p)?;
    Ok(dir.to_path_buf())
}
