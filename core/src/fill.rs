//! Initial fill: particles placed uniformly at random in the domain, without overlaps,
//! with equal speeds and isotropic directions (the paper's box experiment).
//!
//! Placement uses the contact radius (the radius times the detector's contact scale,
//! sqrt(F) for probe particles), so that no pair starts inside its collision distance.
//!
//! - Effective volume fraction up to 0.25: random sequential addition (RSA) with a cell
//!   grid; uniform and cheap (the RSA jamming limit is 0.38).
//! - Above (monodisperse only, up to 0.64, random close packing): a face-centred cubic
//!   lattice with N sites drawn at random, then hard-sphere Monte Carlo sweeps (in the
//!   lattice order of the sites, so that neighbours are moved one after another) that move
//!   every particle many times its gap, which randomises the positions.
//!
//! Positions and velocities come from separate keyed streams (seed, step 0, `Fill`), so
//! the velocities do not depend on how many placement attempts were made.

use crate::math::{Aabb, Vec3, unit_from_uniform};
use crate::particles::{ParticleState, Particles};
use crate::plugin::{Domain, Obstacle};
use crate::rng::{Purpose, Stream, stream};
use rand::RngExt;

/// Effective volume fraction above which the lattice method is used.
pub const RSA_LIMIT: f64 = 0.25;
/// Random close packing: the largest volume fraction a random fill can have.
pub const RANDOM_CLOSE_PACKING: f64 = 0.64;

/// Refuses a fill whose particles take the volume fraction `phi` of the free volume at
/// their contact radius (radius times sqrt(F) for probe particles), sum N (4/3) pi r_c^3
/// over the volume, above [`RANDOM_CLOSE_PACKING`]: no placement can reach it.
pub fn check_packing(phi: f64) -> Result<(), String> {
    if phi > RANDOM_CLOSE_PACKING {
        return Err(format!(
            "the fill needs a volume fraction of {phi:.3} of the domain at the contact radius \
             (radius times sqrt(F) for probe particles), above random close packing {RANDOM_CLOSE_PACKING}; \
             lower volume_fraction or the probe factor, or enlarge the domain"
        ));
    }
    Ok(())
}

/// One species to place.
#[derive(Clone, Copy, Debug)]
pub struct FillRequest {
    /// Species index.
    pub species: u16,
    /// Number of computational particles.
    pub count: usize,
    /// Contact radius for the no-overlap rule (m).
    pub contact_radius: f64,
    /// Speed of every particle (m/s).
    pub speed: f64,
    /// Velocity added to every particle (m/s).
    pub drift: Vec3,
    /// Temperature (K), if tracked.
    pub temperature: f64,
}

/// Places the requested particles in `region` (periodic along the axes flagged in
/// `periodic`; kept a contact radius away from non-periodic faces and from the obstacle),
/// and, given a `domain` whose shape is not its bounding box (a `sector`), only where it
/// `contains` them. The free volume is the domain's less the obstacle's share of it: the
/// whole body in a box, its `angular_fraction` in a sector (exact for a body symmetric
/// about the sector's axis).
pub fn fill(
    particles: &mut Particles,
    requests: &[FillRequest],
    region: &Aabb,
    periodic: [bool; 3],
    obstacle: Option<&dyn Obstacle>,
    domain: Option<&dyn Domain>,
    seed: u64,
) -> Result<(), String> {
    let total: usize = requests.iter().map(|r| r.count).sum();
    if total == 0 {
        return Ok(());
    }
    let (volume, share) = domain.map_or((region.volume(), 1.0), |d| {
        (d.volume(), d.angular_fraction())
    });
    let free_volume = volume - obstacle.map_or(0.0, |o| o.volume()) * share;
    let outside = |p: &Vec3| domain.is_some_and(|d| !d.contains(p));
    let covered: f64 = requests
        .iter()
        .map(|r| r.count as f64 * 4.0 / 3.0 * std::f64::consts::PI * r.contact_radius.powi(3))
        .sum();
    let phi = covered / free_volume;
    check_packing(phi)?;
    let r_max = requests
        .iter()
        .map(|r| r.contact_radius)
        .fold(0.0, f64::max);
    let mut grid = PlacedGrid::new(region, periodic, 2.0 * r_max, total);
    let monodisperse = requests.iter().all(|r| r.contact_radius == r_max);
    if phi <= RSA_LIMIT || !monodisperse {
        if phi > RSA_LIMIT {
            return Err(format!(
                "a polydisperse fill is limited to an effective volume fraction of {RSA_LIMIT}; \
                 this one needs {phi:.3}: lower the volume fractions"
            ));
        }
        // Largest first: small particles fit into the gaps between large ones.
        let mut order: Vec<&FillRequest> = requests.iter().collect();
        order.sort_by(|a, b| b.contact_radius.total_cmp(&a.contact_radius));
        for req in order {
            let mut rng = stream(seed, 0, Purpose::Fill, req.species as u64);
            let lo = inner_min(region, periodic, req.contact_radius);
            let hi = inner_max(region, periodic, req.contact_radius);
            for n in 0..req.count {
                let mut ok = false;
                for _ in 0..100_000 {
                    let p = Vec3::from_fn(|k, _| {
                        rng.random_range(lo[k]..hi[k].max(lo[k] + f64::MIN_POSITIVE))
                    });
                    if obstacle.is_some_and(|o| o.signed_distance(&p) <= req.contact_radius)
                        || outside(&p)
                    {
                        continue;
                    }
                    if !grid.overlaps(&p, req.contact_radius) {
                        grid.insert(grid.items.len(), &p, req.contact_radius);
                        ok = true;
                        break;
                    }
                }
                if !ok {
                    return Err(format!(
                        "could not place particle {} of {} of species {} without overlap after \
                         100000 tries; lower volume_fraction",
                        n + 1,
                        req.count,
                        req.species
                    ));
                }
            }
        }
        // Restore the request order for the store.
        let mut start = 0;
        let mut by_species = Vec::new();
        let mut sorted: Vec<&FillRequest> = requests.iter().collect();
        sorted.sort_by(|a, b| b.contact_radius.total_cmp(&a.contact_radius));
        for req in sorted {
            by_species.push((req.species, start));
            start += req.count;
        }
        for req in requests {
            let s = by_species
                .iter()
                .find(|(k, _)| *k == req.species)
                .unwrap()
                .1;
            push_species(particles, req, &grid.items[s..s + req.count], seed);
        }
    } else {
        lattice_fill(
            &mut grid, region, periodic, r_max, total, obstacle, &outside, seed,
        )?;
        let mut s = 0;
        for req in requests {
            push_species(particles, req, &grid.items[s..s + req.count], seed);
            s += req.count;
        }
    }
    Ok(())
}

fn inner_min(region: &Aabb, periodic: [bool; 3], r: f64) -> Vec3 {
    Vec3::from_fn(|k, _| region.min[k] + if periodic[k] { 0.0 } else { r })
}

fn inner_max(region: &Aabb, periodic: [bool; 3], r: f64) -> Vec3 {
    Vec3::from_fn(|k, _| region.max[k] - if periodic[k] { 0.0 } else { r })
}

fn push_species(particles: &mut Particles, req: &FillRequest, pos: &[(Vec3, f64)], seed: u64) {
    let mut rng = stream(seed, 0, Purpose::Fill, (1 << 32) + req.species as u64);
    particles.reserve(pos.len());
    for (p, _) in pos {
        let dir = unit_from_uniform(rng.random(), rng.random());
        particles.push(ParticleState {
            pos: *p,
            vel: req.speed * dir + req.drift,
            omega: Vec3::zeros(),
            temp: req.temperature,
            species: req.species,
        });
    }
}

/// FCC lattice, random choice of sites, hard-sphere Monte Carlo.
#[allow(clippy::too_many_arguments)]
fn lattice_fill(
    grid: &mut PlacedGrid,
    region: &Aabb,
    periodic: [bool; 3],
    r: f64,
    n: usize,
    obstacle: Option<&dyn Obstacle>,
    outside: &dyn Fn(&Vec3) -> bool,
    seed: u64,
) -> Result<(), String> {
    let lo = inner_min(region, periodic, r);
    let span = inner_max(region, periodic, r) - lo;
    // Lattice cells per axis: shrink the cubic cell until there are enough free sites.
    let mut a = (4.0 * span.x * span.y * span.z / n as f64).cbrt();
    let sites = loop {
        let cells: [usize; 3] = std::array::from_fn(|k| ((span[k] / a).floor() as usize).max(1));
        let step = Vec3::from_fn(|k, _| span[k] / cells[k] as f64);
        let mut sites = Vec::with_capacity(4 * cells[0] * cells[1] * cells[2]);
        for i in 0..cells[0] {
            for j in 0..cells[1] {
                for l in 0..cells[2] {
                    for b in [
                        [0.0, 0.0, 0.0],
                        [0.5, 0.5, 0.0],
                        [0.5, 0.0, 0.5],
                        [0.0, 0.5, 0.5],
                    ] {
                        let p = lo
                            + Vec3::new(
                                (i as f64 + b[0]) * step.x,
                                (j as f64 + b[1]) * step.y,
                                (l as f64 + b[2]) * step.z,
                            );
                        if obstacle.is_none_or(|o| o.signed_distance(&p) > r) && !outside(&p) {
                            sites.push(p);
                        }
                    }
                }
            }
        }
        let nearest = (0..3)
            .flat_map(|x| (0..3).map(move |y| (x, y)))
            .filter(|(x, y)| x < y)
            .map(|(x, y)| 0.5 * (step[x] * step[x] + step[y] * step[y]).sqrt())
            .fold(f64::INFINITY, f64::min)
            .min(step.min());
        if nearest < 2.0 * r * (1.0 - 1e-12) {
            return Err(format!(
                "cannot pack {n} particles of contact radius {r:e} m into the domain; lower \
                 volume_fraction"
            ));
        }
        if sites.len() >= n {
            break sites;
        }
        a *= 0.98;
    };
    let mut rng = stream(seed, 0, Purpose::Fill, 1 << 40);
    // n of the sites drawn at random (a partial Fisher-Yates shuffle of their indices),
    // then taken in the lattice's order: the sweeps below then move neighbours one after
    // another, and each overlap test reads cells just read (in the order of the draw, each
    // test was cache misses in 27 random cells: 4 minutes for 1e6 particles)
    let mut pick: Vec<u32> = (0..sites.len() as u32).collect();
    for i in 0..n {
        let j = rng.random_range(i..sites.len());
        pick.swap(i, j);
    }
    pick.truncate(n);
    pick.sort_unstable();
    for &s in &pick {
        let p = &sites[s as usize];
        grid.insert(grid.items.len(), p, r);
    }
    // Monte Carlo: 40 sweeps, moves up to a gap-sized step.
    let phi_gap = 0.5 * ((sites.len() as f64 / n as f64).cbrt() - 1.0).max(0.05);
    let delta = 2.0 * r * phi_gap + 0.1 * r;
    let hi = lo + span;
    let mut moves = MoveStream { rng: &mut rng };
    for _ in 0..40 {
        for i in 0..grid.items.len() {
            let old = grid.items[i].0;
            let mut p = old + delta * moves.offset();
            for k in 0..3 {
                if periodic[k] {
                    let l = region.max[k] - region.min[k];
                    p[k] = region.min[k] + (p[k] - region.min[k]).rem_euclid(l);
                }
            }
            if (0..3).any(|k| !periodic[k] && (p[k] < lo[k] || p[k] > hi[k])) {
                continue;
            }
            if obstacle.is_some_and(|o| o.signed_distance(&p) <= r) || outside(&p) {
                continue;
            }
            grid.remove(i, &old);
            let at = if grid.overlaps_except(&p, r, i) {
                old
            } else {
                p
            };
            grid.insert(i, &at, r);
        }
    }
    Ok(())
}

struct MoveStream<'a> {
    rng: &'a mut Stream,
}

impl MoveStream<'_> {
    fn offset(&mut self) -> Vec3 {
        Vec3::from_fn(|_, _| self.rng.random_range(-1.0..1.0))
    }
}

/// The placed particles (centre, radius, in the order placed) and a uniform grid of cells
/// over them, for overlap tests.
struct PlacedGrid {
    min: Vec3,
    size: Vec3,
    cells: [usize; 3],
    periodic: [bool; 3],
    /// The first particle of each cell ([`NO_ITEM`] where empty), the head of a list
    /// through `next`: 4 bytes a cell and 4 a particle, where a vector a cell took 24
    /// bytes a cell and a heap block of at least 160 bytes an occupied one (about 200
    /// bytes a particle at the peak of a fill of 1e6).
    head: Vec<u32>,
    /// The next particle in the same cell.
    next: Vec<u32>,
    /// Each placed particle's centre and radius, by its index.
    items: Vec<(Vec3, f64)>,
}

/// The end of a cell's list in [`PlacedGrid`].
const NO_ITEM: u32 = u32::MAX;

impl PlacedGrid {
    /// Cells at least `cell` wide, at most about two per particle.
    fn new(region: &Aabb, periodic: [bool; 3], cell: f64, particles: usize) -> Self {
        let size = region.size();
        let mut cells: [usize; 3] =
            std::array::from_fn(|k| ((size[k] / cell).floor() as usize).clamp(1, 1 << 12));
        while cells.iter().product::<usize>() > 2 * particles + 64 {
            cells = cells.map(|c| (c - c / 4).max(1));
        }
        Self {
            min: region.min,
            size,
            cells,
            periodic,
            head: vec![NO_ITEM; cells[0] * cells[1] * cells[2]],
            next: Vec::with_capacity(particles),
            items: Vec::with_capacity(particles),
        }
    }

    fn coord(&self, p: &Vec3) -> [usize; 3] {
        std::array::from_fn(|k| {
            let c = ((p[k] - self.min[k]) / self.size[k] * self.cells[k] as f64).floor();
            (c.max(0.0) as usize).min(self.cells[k] - 1)
        })
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[0] * self.cells[1] + c[1]) * self.cells[2] + c[2]
    }

    /// Places particle `i` of centre `p` and radius `r`.
    fn insert(&mut self, i: usize, p: &Vec3, r: f64) {
        let k = self.index(self.coord(p));
        if self.items.len() <= i {
            self.items.resize(i + 1, (Vec3::zeros(), 0.0));
            self.next.resize(i + 1, NO_ITEM);
        }
        self.items[i] = (*p, r);
        self.next[i] = self.head[k];
        self.head[k] = i as u32;
    }

    /// Takes particle `i`, placed at `p`, out.
    fn remove(&mut self, i: usize, p: &Vec3) {
        let k = self.index(self.coord(p));
        let i = i as u32;
        if self.head[k] == i {
            self.head[k] = self.next[i as usize];
            return;
        }
        let mut j = self.head[k];
        while j != NO_ITEM {
            let after = self.next[j as usize];
            if after == i {
                self.next[j as usize] = self.next[i as usize];
                return;
            }
            j = after;
        }
    }

    fn overlaps(&self, p: &Vec3, r: f64) -> bool {
        self.overlaps_except(p, r, usize::MAX)
    }

    /// Whether a sphere of centre `p` and radius `r` overlaps a placed particle other than
    /// `skip` (periodic axes by the nearest image).
    fn overlaps_except(&self, p: &Vec3, r: f64, skip: usize) -> bool {
        let c = self.coord(p);
        // the cells -1, 0, +1 along an axis, each once (wrapped where periodic, cut
        // where not)
        let range = |k: usize| -> ([usize; 3], usize) {
            let n = self.cells[k];
            let mut v = [0; 3];
            let mut m = 0;
            for d in [-1i64, 0, 1] {
                let x = c[k] as i64 + d;
                let x = if self.periodic[k] {
                    x.rem_euclid(n as i64) as usize
                } else if (0..n as i64).contains(&x) {
                    x as usize
                } else {
                    continue;
                };
                if !v[..m].contains(&x) {
                    v[m] = x;
                    m += 1;
                }
            }
            (v, m)
        };
        let (rx, ry, rz) = (range(0), range(1), range(2));
        for &x in &rx.0[..rx.1] {
            for &y in &ry.0[..ry.1] {
                for &z in &rz.0[..rz.1] {
                    let mut j = self.head[self.index([x, y, z])];
                    while j != NO_ITEM {
                        let (q, rq) = self.items[j as usize];
                        let this = j as usize;
                        j = self.next[this];
                        if this == skip {
                            continue;
                        }
                        let mut d = p - q;
                        for k in 0..3 {
                            if self.periodic[k] {
                                // the nearest image (both centres lie in the box)
                                let l = self.size[k];
                                if d[k] > 0.5 * l {
                                    d[k] -= l;
                                } else if d[k] < -0.5 * l {
                                    d[k] += l;
                                }
                            }
                        }
                        if d.norm_squared() < (r + rq) * (r + rq) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_gap(p: &Particles, r: f64, size: f64) -> f64 {
        let mut best = f64::INFINITY;
        for i in 0..p.len() {
            for j in 0..i {
                let mut d = p.pos[i] - p.pos[j];
                for k in 0..3 {
                    d[k] -= size * (d[k] / size).round();
                }
                best = best.min(d.norm() - 2.0 * r);
            }
        }
        best
    }

    fn request(count: usize, r: f64) -> FillRequest {
        FillRequest {
            species: 0,
            count,
            contact_radius: r,
            speed: 3.0,
            drift: Vec3::zeros(),
            temperature: 300.0,
        }
    }

    fn fill_box(count: usize, r: f64, seed: u64) -> Particles {
        let region = Aabb::new(Vec3::zeros(), Vec3::repeat(1.0));
        let mut p = Particles::new(1.0, false, false);
        fill(
            &mut p,
            &[request(count, r)],
            &region,
            [true; 3],
            None,
            None,
            seed,
        )
        .unwrap();
        p
    }

    #[test]
    fn the_grid_finds_an_overlap_where_all_pairs_do() {
        // a box periodic along x and z, closed along y, with cells of several sizes (each
        // at least the largest sum of radii, as the fill makes them); probe spheres of three
        // radii against a brute-force sweep of all placed spheres by the nearest image
        let region = Aabb::new(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(1.0, 1.5, 3.0));
        let periodic = [true, false, true];
        let size = region.size();
        let mut rng = stream(3, 0, Purpose::Fill, 0);
        let mut inside = || Vec3::from_fn(|k, _| rng.random_range(region.min[k]..region.max[k]));
        for cell in [0.15, 0.3, 1.1] {
            let mut grid = PlacedGrid::new(&region, periodic, cell, 400);
            let placed: Vec<(Vec3, f64)> = (0..200)
                .map(|i| (inside(), if i % 2 == 0 { 0.05 } else { 0.03 }))
                .collect();
            for (i, (p, r)) in placed.iter().enumerate() {
                grid.insert(i, p, *r);
            }
            let (mut hits, mut misses) = (0, 0);
            for t in 0..4000 {
                let p = inside();
                let r = [0.01, 0.05, 0.1][t % 3];
                let skip = t % 250;
                let brute = placed.iter().enumerate().any(|(j, (q, rq))| {
                    let mut d = p - q;
                    for k in 0..3 {
                        if periodic[k] {
                            d[k] -= size[k] * (d[k] / size[k]).round();
                        }
                    }
                    j != skip && d.norm() < r + rq
                });
                assert_eq!(
                    grid.overlaps_except(&p, r, skip),
                    brute,
                    "cell {cell}, probe {t}"
                );
                if brute { hits += 1 } else { misses += 1 }
            }
            // both outcomes are met, across the periodic faces as well
            assert!(hits > 100 && misses > 100, "{hits} {misses}");
        }
        // a removed particle is no longer met
        let mut grid = PlacedGrid::new(&region, periodic, 0.1, 10);
        let q = Vec3::new(-0.99, 0.5, 2.5);
        grid.insert(0, &q, 0.02);
        assert!(grid.overlaps(&Vec3::new(0.99, 0.5, 2.5), 0.02));
        grid.remove(0, &q);
        assert!(!grid.overlaps(&Vec3::new(0.99, 0.5, 2.5), 0.02));
    }

    #[test]
    fn sparse_fill_has_no_overlaps_and_equal_speeds() {
        // phi = 500 * 4/3 pi 0.03^3 = 0.057
        let p = fill_box(500, 0.03, 7);
        assert_eq!(p.len(), 500);
        assert!(min_gap(&p, 0.03, 1.0) >= 0.0);
        for v in &p.vel {
            assert!((v.norm() - 3.0).abs() < 1e-12);
        }
    }

    #[test]
    fn dense_fill_reaches_0_5_without_overlaps() {
        // phi = 2000 * 4/3 pi r^3 = 0.5
        let r = (0.5 / 2000.0 / (4.0 / 3.0 * std::f64::consts::PI)).cbrt();
        let p = fill_box(2000, r, 3);
        assert_eq!(p.len(), 2000);
        assert!(min_gap(&p, r, 1.0) >= -1e-12);
    }

    #[test]
    fn sparse_fill_is_uniform() {
        // Counts in 8 octants of 4000 particles: chi-square with 7 dof below 24.3 (p = 0.001).
        let p = fill_box(4000, 0.005, 11);
        let mut counts = [0.0f64; 8];
        for x in &p.pos {
            let k = (x.x >= 0.5) as usize * 4 + (x.y >= 0.5) as usize * 2 + (x.z >= 0.5) as usize;
            counts[k] += 1.0;
        }
        let chi2: f64 = counts.iter().map(|c| (c - 500.0).powi(2) / 500.0).sum();
        assert!(chi2 < 24.3, "chi2 = {chi2}, counts {counts:?}");
    }

    #[test]
    fn isotropic_directions_have_zero_mean_and_a_third_per_axis() {
        let p = fill_box(4000, 0.002, 5);
        let n = p.len() as f64;
        let mean: Vec3 = p.vel.iter().sum::<Vec3>() / (3.0 * n);
        // each component of a unit vector: mean 0, variance 1/3
        let tol = 4.0 * (1.0 / 3.0 / n).sqrt();
        assert!(mean.norm() < 2.0 * tol, "{mean:?}");
        let sx: f64 = p.vel.iter().map(|v| (v.x / 3.0).powi(2)).sum::<f64>() / n;
        assert!((sx - 1.0 / 3.0).abs() < 0.03, "{sx}");
    }

    #[test]
    fn above_random_close_packing_is_an_error() {
        let region = Aabb::new(Vec3::zeros(), Vec3::repeat(1.0));
        let mut p = Particles::new(1.0, false, false);
        let r = (0.7 / 100.0 / (4.0 / 3.0 * std::f64::consts::PI)).cbrt();
        let e = fill(
            &mut p,
            &[request(100, r)],
            &region,
            [true; 3],
            None,
            None,
            1,
        )
        .unwrap_err();
        assert!(e.contains("random close packing"), "{e}");
    }

    #[test]
    fn same_seed_same_fill() {
        assert_eq!(fill_box(300, 0.02, 9), fill_box(300, 0.02, 9));
        assert_ne!(fill_box(300, 0.02, 9).pos, fill_box(300, 0.02, 10).pos);
    }
}
