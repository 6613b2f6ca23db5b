//! The periodic box of alumina spheres that tests and benchmarks build, one template for
//! both (benches include this file by path).

/// A cube of edge `size` (m), periodic on every axis, filled at volume fraction `phi`
/// with spheres of diameter `diameter` (m) of density 3987 kg/m^3, all at `speed` (m/s)
/// in isotropic directions; `steps` steps of `dt` (s), outputs every `every` steps.
#[derive(Clone, Copy, Debug)]
pub struct PeriodicBox {
    /// Edge (m).
    pub size: f64,
    /// Particle diameter (m).
    pub diameter: f64,
    /// Volume fraction.
    pub phi: f64,
    /// Particle speed (m/s).
    pub speed: f64,
    /// Step (s).
    pub dt: f64,
    /// Steps.
    pub steps: u64,
    /// Steps between outputs.
    pub every: u64,
}

impl PeriodicBox {
    /// The case text, with `collisions` the body of its `[collisions]` table and `extra`
    /// appended (more tables). It starts with `\n[run]\n`, so that callers may add keys
    /// to `[run]` by replacing that line.
    pub fn case(&self, collisions: &str, extra: &str) -> String {
        let Self {
            size,
            diameter,
            phi,
            speed,
            dt,
            steps,
            every,
        } = *self;
        format!(
            r#"
[run]
dt = {dt:e}
steps = {steps}

[domain]
type = "periodic_box"
size = [{size:e}, {size:e}, {size:e}]

[particles]
material = {{ density = 3987.0, heat_capacity = 753.0 }}
diameter = {diameter:e}
fill = {{ volume_fraction = {phi:e}, speed = {speed:e} }}

[collisions]
{collisions}

[output]
every = {every}

{extra}
"#
        )
    }
}
