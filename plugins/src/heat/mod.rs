//! Heat laws (Nusselt number): `ranz_marshall` and `kavanau` (its compressible
//! correction).

mod kavanau;
mod ranz_marshall;

pub use kavanau::{Kavanau, KavanauConfig};
pub use ranz_marshall::{RanzMarshall, RanzMarshallConfig};
