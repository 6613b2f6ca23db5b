//! `cross_section = { type = "power_law", nu = 0.25, speed = "100 m/s" }`: the
//! variable-hard-sphere form sigma = pi d^2 (g_ref / g)^(2 nu), d = r_i + r_j and
//! 0 <= nu <= 1/2: sigma g = pi d^2 g_ref^(2 nu) g^(1 - 2 nu) (m^3/s); nu = 0 is `hard_sphere`.
use dusty::build::{BuildCtx, ParamError};
use dusty::plugin::{CrossSection, CrossSectionConfig, PairSpeed};
use dusty::{
    typetag,
    units::{Ratio, Speed},
};
/// Config: `nu` in [0, 1/2], the reference speed `speed` (m/s, > 0).
#[derive(Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerLawConfig {
    nu: Ratio,
    speed: Speed,
}
#[typetag::serde(name = "power_law")]
impl CrossSectionConfig for PowerLawConfig {
    fn build(&self, ctx: &BuildCtx) -> Result<Box<dyn CrossSection>, ParamError> {
        let nu = ctx.within("nu", self.nu.si(), 0.0, 0.5)?;
        let g_ref = ctx.positive("speed", self.speed.si())?;
        Ok(Box::new(PowerLaw(g_ref.powf(2.0 * nu), 1.0 - 2.0 * nu)))
    }
}
dusty::register_plugin!(CrossSection, "power_law", "sigma = pi d^2 (g0/g)^(2 nu)");
/// sigma g = pi d^2 .0 g^.1: `.0` = g_ref^(2 nu), `.1` = 1 - 2 nu.
#[derive(Debug)]
pub struct PowerLaw(pub f64, pub f64);
impl CrossSection for PowerLaw {
    fn sigma_g(&self, pairs: &[PairSpeed], out: &mut [f64]) {
        for (p, sg) in pairs.iter().zip(out) {
            *sg = self.bound(0.5 * p.contact, p.speed); // the same bits as pi d^2 ...
        }
    }
    /// sigma g at d = 2 r: it grows with d and g.
    fn bound(&self, radius: f64, speed: f64) -> f64 {
        std::f64::consts::PI * 4.0 * radius * radius * self.0 * speed.powf(self.1)
    }
}
