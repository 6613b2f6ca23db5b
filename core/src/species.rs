//! Particle species: material and size, shared by all particles of the species.
//!
//! A particle stores only its species index (`u16`); radius, mass and moment of inertia
//! are looked up here. Particles are homogeneous spheres (the paper's model).

/// What a particle is made of.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Density rho_p (kg/m^3).
    pub density: f64,
    /// Specific heat capacity c_p (J/(kg K)).
    pub heat_capacity: f64,
    /// Grey-body emissivity (0..1) for radiative heat exchange.
    pub emissivity: f64,
    /// Melting temperature (K), if known; diagnostics report particles above it.
    pub melting_point: Option<f64>,
}

/// One species of monosized spherical particles.
#[derive(Clone, Debug, PartialEq)]
pub struct Species {
    /// Name used in outputs.
    pub name: String,
    /// Material.
    pub material: Material,
    /// Diameter d (m).
    pub diameter: f64,
    /// Radius a = d/2 (m).
    pub radius: f64,
    /// Mass m = rho_p pi d^3 / 6 (kg).
    pub mass: f64,
    /// Moment of inertia I = (2/5) m a^2 (kg m^2).
    pub inertia: f64,
}

impl Species {
    /// A species of diameter `diameter` (m) of `material`.
    ///
    /// ```
    /// use dusty_core::species::{Material, Species};
    /// let al2o3 = Material { density: 3987.0, heat_capacity: 753.0, emissivity: 0.0, melting_point: None };
    /// let s = Species::new("Al2O3", al2o3, 10e-6);
    /// // m = 3987 * pi * (1e-5)^3 / 6 = 2.0875e-12 kg
    /// assert!((s.mass - 2.08758e-12).abs() < 1e-16);
    /// ```
    pub fn new(name: impl Into<String>, material: Material, diameter: f64) -> Self {
        let radius = 0.5 * diameter;
        let mass = material.density * std::f64::consts::PI * diameter.powi(3) / 6.0;
        Self {
            name: name.into(),
            material,
            diameter,
            radius,
            mass,
            inertia: 0.4 * mass * radius * radius,
        }
    }

    /// Volume of one particle, pi d^3 / 6 (m^3).
    pub fn volume(&self) -> f64 {
        std::f64::consts::PI * self.diameter.powi(3) / 6.0
    }

    /// Stokes relaxation time tau = rho_p d^2 / (18 mu) (s) in a gas of viscosity `mu` (Pa s).
    pub fn stokes_time(&self, mu: f64) -> f64 {
        self.material.density * self.diameter * self.diameter / (18.0 * mu)
    }
}

/// All species of a scene, indexed by the particle's `species` number.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpeciesTable {
    list: Vec<Species>,
}

impl SpeciesTable {
    /// A table from a list (at most 65536 species).
    pub fn new(list: Vec<Species>) -> Self {
        assert!(list.len() <= u16::MAX as usize + 1);
        Self { list }
    }
    /// The species with index `k`.
    #[inline]
    pub fn get(&self, k: u16) -> &Species {
        &self.list[k as usize]
    }
    /// All species.
    pub fn iter(&self) -> impl Iterator<Item = &Species> {
        self.list.iter()
    }
    /// Number of species.
    pub fn len(&self) -> usize {
        self.list.len()
    }
    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
    /// The largest particle radius (m), 0 if there is no species.
    pub fn max_radius(&self) -> f64 {
        self.list.iter().map(|s| s.radius).fold(0.0, f64::max)
    }
}
