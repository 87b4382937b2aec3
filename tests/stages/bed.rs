//! One small settled bed shared by the vibration and pull tests.

use std::sync::OnceLock;
use tangle::World;
use tangle::scene::Container;
use tangle::stage::{Pluviation, PluviationRecord, Settling};

/// The small test container.
pub fn container() -> Container {
    Container {
        length: 24e-3,
        width: 20e-3,
        height: 30e-3,
    }
}

/// Ten staples pluviated into the small container (settled at 1 % of m·g·d per staple).
pub fn stage() -> Pluviation {
    Pluviation {
        staples: 10,
        container: container(),
        drop_top: 15e-3,
        seed: 5,
        settling: Settling {
            fraction: 1e-2,
            check_interval: 1000,
            checks: 3,
            max_time: 1.0,
        },
        ..Default::default()
    }
}

/// The settled bed and its record (computed once per test binary).
pub fn settled() -> &'static (World, PluviationRecord) {
    static BED: OnceLock<(World, PluviationRecord)> = OnceLock::new();
    BED.get_or_init(|| {
        let s = stage();
        let mut w = s.build(tangle::Model::paper()).unwrap();
        let rec = s.settle(&mut w).unwrap();
        (w, rec)
    })
}
