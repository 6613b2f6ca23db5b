use super::*;
use proptest::prelude::*;

/// The cells of a span, listed.
fn cells(g: &BroadPhaseGrid, k: usize, lo: f64, hi: f64, out: &mut Vec<usize>) {
    out.clear();
    out.extend(walk(g.span(k, lo, hi), g.n[k]));
}

#[test]
fn a_box_s_home_is_the_cell_of_its_centre_where_it_fits() {
    // boxes of all widths up to two cells, centres inside and outside the domain along
    // a periodic axis (x, z) and a closed one (y): home() against coord() and fits()
    let size = Vec3::new(1.0, 0.7, 0.4);
    let g = BroadPhaseGrid::new(&size, [true, false, true], 0.1, 10_000);
    let mut rng = crate::rng::stream(11, 0, crate::rng::Purpose::Fill, 0);
    use rand::RngExt;
    let (mut homes, mut nones) = (0, 0);
    for _ in 0..100_000 {
        let c = Vec3::from_fn(|k, _| rng.random_range(-0.3..size[k] + 0.3));
        let e = Vec3::from_fn(|_, _| rng.random_range(0.0..0.2));
        let b = Box32::new(&(c - 0.5 * e), &(c + 0.5 * e), &Vec3::zeros());
        let mut inside = true;
        let cc: [usize; 3] = std::array::from_fn(|k| {
            let (x, ok) = g.coord(k, b.centre(k));
            inside &= ok;
            x
        });
        let want = (inside && g.fits(&b, cc)).then_some(cc);
        assert_eq!(g.home(&b), want, "{b:?}");
        if want.is_some() {
            homes += 1
        } else {
            nones += 1
        }
    }
    assert!(homes > 10_000 && nones > 10_000, "{homes} {nones}");
}

#[test]
fn a_range_of_cells_wraps_as_the_euclidean_remainder() {
    // ranges within one period of the box and far outside it (the division's branch),
    // on a periodic axis (x) and a closed one (y): the cells against each whole number
    // of the range wrapped by rem_euclid (or clamped), and the z runs against them
    let size = Vec3::new(1.0, 1.0, 1.0);
    let g = BroadPhaseGrid::new(&size, [true, false, true], 0.1, 10_000);
    let n = g.n[0] as i64;
    let mut out = Vec::new();
    for a in -25i64..25 {
        for len in 0..n + 2 {
            let (lo, hi) = (
                (a as f64 + 0.5) * g.width[0],
                (a + len) as f64 * g.width[0] + 0.05 * g.width[0],
            );
            let whole: Vec<i64> = (a..=a + len).collect();
            let want: Vec<usize> = if whole.len() as i64 >= n {
                (0..n as usize).collect()
            } else {
                whole.iter().map(|c| c.rem_euclid(n) as usize).collect()
            };
            cells(&g, 0, lo, hi, &mut out);
            assert_eq!(out, want, "periodic x from cell {a}, {len} more");
            let (runs, k) = g.z_runs(lo, hi);
            let from_runs: Vec<usize> = runs[..k].iter().flat_map(|&(p, q)| p..=q).collect();
            assert_eq!(from_runs, want, "periodic z from cell {a}, {len} more");
            let top = g.n[1] as i64 - 1;
            let want: Vec<usize> =
                (a.clamp(0, top) as usize..=(a + len).clamp(0, top) as usize).collect();
            cells(&g, 1, lo, hi, &mut out);
            assert_eq!(out, want, "closed y from cell {a}, {len} more");
        }
    }
    for c in [
        -3.0e6, -20.0, -11.0, -10.0, -1.0, 0.0, 9.0, 10.0, 19.0, 20.0, 35.0, 4.0e6,
    ] {
        assert_eq!(wrap(c, 10), (c as i64).rem_euclid(10) as usize, "{c}");
    }
}

#[test]
fn a_face_is_met_where_the_distance_to_it_falls_through_zero() {
    // straight: 1 from the face at 2 towards it
    assert_eq!(first_exit(0.0, -2.0, 1.0, 0.0, 1.0), Some(0.5));
    // too far for the step, or moving away
    assert_eq!(first_exit(0.0, -2.0, 1.0, 0.0, 0.4), None);
    assert_eq!(first_exit(0.0, 2.0, 1.0, 0.0, 10.0), None);
    // on the face: outwards now, inwards never (a particle just reflected)
    assert_eq!(first_exit(0.0, -1.0, 0.0, 0.25, 1.0), Some(0.25));
    assert_eq!(first_exit(0.0, 1.0, 0.0, 0.0, 1.0), None);
    // just reflected and curving back: g = s - s^2 meets the face again at s = 1
    assert_eq!(first_exit(-1.0, 1.0, 0.0, 0.0, 2.0), Some(1.0));
    // a path grazing the face, g = (s - 1)^2, does not cross it
    assert_eq!(first_exit(1.0, -2.0, 1.0, 0.0, 2.0), None);
    // the first of two crossings, g = (s - 1)(s - 3) from inside: at 1 (out), 3 is in
    assert_eq!(first_exit(1.0, -4.0, 3.0, 0.0, 5.0), Some(1.0));
    // past the face and moving out at the window's start: at once
    assert_eq!(first_exit(0.0, -1.0, -1e-18, 0.5, 1.0), Some(0.5));
    // the stable roots: 1e-3 from the face at 1 m/s with a large acceleration towards
    // it, s = 1e-3 to first order, where q / a would cancel
    let s = first_exit(-1e6, -1.0, 1e-3, 0.0, 1.0).unwrap();
    assert!((-1e6 * s * s - s + 1e-3).abs() < 1e-18, "{s}");
}

/// The branch-free box test against the images written out: two boxes (shorter than
/// half a period, centres in the domain) overlap where, on every axis, the interval
/// of `bj` shifted by one of -1, 0, +1 periods (on a periodic axis; 0 on another)
/// meets that of `bi`, and the image returned is that shift. The pair search's
/// [`BoxTest`] gives the same outcome and image to the bit.
#[test]
fn boxes_overlap_where_an_image_of_one_meets_the_other() {
    let g = StepGeom {
        dt: 1.0,
        period: [1.0, 0.0, 2.0],
        periodic: [true, false, true],
    };
    let top = [1.0, 1.0, 2.0];
    let mut rng = crate::rng::stream(11, 0, crate::rng::Purpose::Fill, 0);
    use rand::RngExt;
    let (mut hits, mut wrapped) = (0, 0);
    for _ in 0..200_000 {
        let make = |rng: &mut rand::rngs::Xoshiro256PlusPlus| {
            let c = Vec3::from_fn(|k, _| rng.random_range(0.0..top[k]));
            let e = Vec3::from_fn(|_, _| rng.random_range(0.0..0.45));
            (c - 0.5 * e, c + 0.5 * e)
        };
        let (lo_i, hi_i) = make(&mut rng);
        let (lo_j, hi_j) = make(&mut rng);
        let mut expected = Some([0.0f32; 3]);
        let mut near_touch = false;
        for k in 0..3 {
            let shifts: &[f64] = if g.periodic[k] {
                &[-1.0, 0.0, 1.0]
            } else {
                &[0.0]
            };
            let mut meets = None;
            for &m in shifts {
                let l = m * g.period[k];
                let gap = (lo_j[k] - l - hi_i[k]).max(lo_i[k] - (hi_j[k] - l));
                near_touch |= gap.abs() < 1e-5;
                if gap <= 0.0 {
                    meets = Some(m as f32);
                }
            }
            match (meets, expected.as_mut()) {
                (Some(m), Some(im)) => im[k] = m,
                _ => expected = None,
            }
        }
        let (bi, bj) = (
            Box32::new(&lo_i, &hi_i, &Vec3::zeros()),
            Box32::new(&lo_j, &hi_j, &Vec3::zeros()),
        );
        let (hit, image) = overlap(&g, &bi, &bj);
        // the probe of the pair search: the same outcome and image to the bit, near
        // touching pairs included
        let mut c = Candidate::default();
        let lanes_hit = BoxTest::new(&g, &bi).test(&bj, 7, &mut c) == 1;
        assert_eq!((lanes_hit, c.j), (hit, 7), "{bi:?} {bj:?}");
        assert_eq!(c.image.map(f32::to_bits), image.map(f32::to_bits));
        if near_touch {
            continue;
        }
        assert_eq!(hit, expected.is_some(), "{bi:?} {bj:?}");

        if let Some(im) = expected {
            assert_eq!(image, im, "{bi:?} {bj:?}");
            hits += 1;
            wrapped += im.iter().any(|&m| m != 0.0) as usize;
        }
    }
    assert!(
        hits > 1000 && wrapped > 100,
        "{hits} hits, {wrapped} across a face"
    );
    // boxes touching exactly (a face shared, in place and across the periodic face
    // of x) overlap; centres exactly half a period apart take the image 0; boxes at
    // the two ends of the closed axis y do not meet
    let b = |lo: [f32; 3], hi: [f32; 3]| Box32 { lo, hi };
    // (dyadic coordinates: every sum and difference exact in f32)
    let cases = [
        (
            b([0.125; 3], [0.25; 3]),
            b([0.25, 0.125, 0.125], [0.375, 0.25, 0.25]),
            true,
            [0.0; 3],
        ),
        (
            b([0.0, 0.125, 0.125], [0.125, 0.25, 0.25]),
            b([0.875, 0.125, 0.125], [1.0, 0.25, 0.25]),
            true,
            [1.0, 0.0, 0.0],
        ),
        (
            b([0.125; 3], [0.25; 3]),
            b([0.625, 0.125, 0.125], [0.75, 0.25, 0.25]),
            false,
            [0.0; 3],
        ),
        (
            b([0.125; 3], [0.25; 3]),
            b([0.125, 0.25, 0.125], [0.25, 0.375, 0.25]),
            true,
            [0.0; 3],
        ),
        (
            b([0.125, 0.0, 0.125], [0.25, 0.125, 0.25]),
            b([0.125, 0.875, 0.125], [0.25, 1.0, 0.25]),
            false,
            [0.0; 3],
        ),
    ];
    for (bi, bj, touch, im) in cases {
        let mut c = Candidate::default();
        let hit = BoxTest::new(&g, &bi).test(&bj, 0, &mut c) == 1;
        assert_eq!(overlap(&g, &bi, &bj), (touch, c.image), "{bi:?} {bj:?}");
        assert_eq!((hit, c.image), (touch, im), "{bi:?} {bj:?}");
    }
}

proptest! {
    /// The f32 box holds the f64 box it was made from, whatever the magnitude and
    /// sign (the branchless outward rounding of `Box32::new`), and is not more than a
    /// few f32 roundings wider.
    #[test]
    fn an_f32_box_holds_its_f64_box(
        x in prop::array::uniform3(-1.0f64..1.0),
        e in prop::array::uniform3(0.0f64..1e-3),
        scale in -45i32..3,
    ) {
        let s = 10f64.powi(scale);
        let lo = Vec3::from(x) * s;
        let hi = lo + Vec3::from(e) * s;
        let b = Box32::new(&lo, &hi, &Vec3::zeros());
        for k in 0..3 {
            prop_assert!(b.lo[k] as f64 <= lo[k], "lo {} > {}", b.lo[k], lo[k]);
            prop_assert!(b.hi[k] as f64 >= hi[k], "hi {} < {}", b.hi[k], hi[k]);
            let slack = 1e-6 * lo[k].abs().max(hi[k].abs()) + 1e-29;
            prop_assert!(lo[k] - b.lo[k] as f64 <= slack && b.hi[k] as f64 - hi[k] <= slack);
        }
    }
}

#[test]
fn a_box_at_zero_and_at_f32_subnormals_is_held() {
    for v in [0.0, 1e-40, -1e-40, 1e-45, f64::MIN_POSITIVE, 3.0e38] {
        let p = Vec3::repeat(v);
        let b = Box32::new(&p, &p, &Vec3::zeros());
        assert!(b.lo[0] as f64 <= v && b.hi[0] as f64 >= v, "{v}: {b:?}");
    }
}

/// A box that fits its home cell grown by half a cell is found from every box that
/// overlaps it: the search's cell range meets the home cell (periodic axis included).
#[test]
fn the_search_range_meets_the_home_cell_of_every_overlapping_fitting_box() {
    let size = Vec3::repeat(1.0);
    let g = BroadPhaseGrid::new(&size, [true, false, true], 0.1, 10_000);
    let mut out = Vec::new();
    let mut rng = crate::rng::stream(7, 0, crate::rng::Purpose::Fill, 0);
    use rand::RngExt;
    let mut checked = 0;
    for _ in 0..20_000 {
        let c: Vec3 = Vec3::from_fn(|_, _| rng.random_range(-0.05..1.05));
        let e: Vec3 = Vec3::from_fn(|_, _| rng.random_range(0.0..0.1));
        let bj = Box32::new(&(c - 0.5 * e), &(c + 0.5 * e), &Vec3::zeros());
        let home: [usize; 3] = std::array::from_fn(|k| g.coord(k, bj.centre(k)).0);
        if !g.fits(&bj, home) {
            continue;
        }
        // a box touching bj from the +x side, wrapped into the box on periodic x
        let lo_i = Vec3::new(bj.hi[0] as f64, bj.lo[1] as f64, bj.lo[2] as f64);
        let lo_i = Vec3::new(lo_i.x - 1.0 * (lo_i.x >= 1.0) as i32 as f64, lo_i.y, lo_i.z);
        let bi = Box32::new(&lo_i, &(lo_i + Vec3::repeat(0.01)), &Vec3::zeros());
        for k in 0..3 {
            let hw = 0.5 * g.width[k];
            cells(&g, k, bi.lo[k] as f64 - hw, bi.hi[k] as f64 + hw, &mut out);
            assert!(
                out.contains(&home[k]),
                "axis {k}: {bi:?} misses home {home:?} of {bj:?}"
            );
        }
        checked += 1;
    }
    assert!(checked > 10_000, "only {checked} fitting boxes");
}
