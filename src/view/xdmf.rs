//! XDMF 2 sidecars (read by ParaView and VisIt through VTK's `vtkXdmfReader`): XML that points
//! into the state's HDF5 file and its view file by paths relative to the sidecar.
//!
//! One spatial collection per state: `particles` (a Polyvertex cloud with explicit connectivity
//! `particles/id`, attributes radius, staple, velocity, entanglement, backbone force, in force
//! chain), `walls` (quadrilaterals) and `rods` (axis segments with a radius attribute: apply
//! ParaView's Tube filter with "vary radius by absolute scalar" to see cylinders). A temporal
//! collection strings several states together so ParaView plays them as an animation.

use std::fmt::Write as _;

/// What a state's grid needs to know: file names relative to the sidecar and array sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct StateGrid {
    /// Name shown in the viewer (e.g. `vibration_N000002`).
    pub name: String,
    /// The state file, relative to the sidecar.
    pub state_file: String,
    /// The view file, relative to the sidecar.
    pub view_file: String,
    /// Spheres.
    pub spheres: usize,
    /// Active walls.
    pub walls: usize,
    /// Active rods.
    pub rods: usize,
}

fn item(out: &mut String, dims: &str, kind: (&str, u8), path: &str) {
    let _ = writeln!(
        out,
        "          <DataItem Dimensions=\"{dims}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">{path}</DataItem>",
        kind.0, kind.1
    );
}

const F64: (&str, u8) = ("Float", 8);
const U32: (&str, u8) = ("UInt", 4);
const U8: (&str, u8) = ("UChar", 1);

fn attribute(out: &mut String, name: &str, kind: &str, dims: &str, ty: (&str, u8), path: &str) {
    let _ = writeln!(
        out,
        "        <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"Node\">"
    );
    item(out, dims, ty, path);
    let _ = writeln!(out, "        </Attribute>");
}

/// The XML of one state: a spatial collection, with a `<Time>` if `time` is given.
pub fn state_grid(g: &StateGrid, time: Option<f64>) -> String {
    let mut s = String::new();
    let o = &mut s;
    let _ = writeln!(
        o,
        "    <Grid Name=\"{}\" GridType=\"Collection\" CollectionType=\"Spatial\">",
        g.name
    );
    if let Some(t) = time {
        let _ = writeln!(o, "      <Time Value=\"{t:e}\"/>");
    }
    let n = g.spheres;
    let (st, vw) = (&g.state_file, &g.view_file);
    let _ = writeln!(o, "      <Grid Name=\"particles\" GridType=\"Uniform\">");
    let _ = writeln!(
        o,
        "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\" NodesPerElement=\"1\">"
    );
    item(o, &format!("{n} 1"), U32, &format!("{st}:/particles/id"));
    let _ = writeln!(o, "        </Topology>");
    let _ = writeln!(o, "        <Geometry GeometryType=\"XYZ\">");
    item(
        o,
        &format!("{n} 3"),
        F64,
        &format!("{st}:/particles/position"),
    );
    let _ = writeln!(o, "        </Geometry>");
    let scalar = format!("{n}");
    let vector = format!("{n} 3");
    attribute(
        o,
        "radius",
        "Scalar",
        &scalar,
        F64,
        &format!("{st}:/particles/radius"),
    );
    attribute(
        o,
        "staple",
        "Scalar",
        &scalar,
        U32,
        &format!("{st}:/particles/staple"),
    );
    attribute(
        o,
        "velocity",
        "Vector",
        &vector,
        F64,
        &format!("{st}:/particles/velocity"),
    );
    attribute(
        o,
        "entanglement",
        "Scalar",
        &scalar,
        F64,
        &format!("{vw}:/particles/entanglement"),
    );
    attribute(
        o,
        "backbone_force",
        "Scalar",
        &scalar,
        F64,
        &format!("{vw}:/particles/backbone_force"),
    );
    attribute(
        o,
        "in_force_chain",
        "Scalar",
        &scalar,
        U8,
        &format!("{vw}:/particles/in_force_chain"),
    );
    let _ = writeln!(o, "      </Grid>");
    if g.walls > 0 {
        let w = g.walls;
        let _ = writeln!(o, "      <Grid Name=\"walls\" GridType=\"Uniform\">");
        let _ = writeln!(
            o,
            "        <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"{w}\" NodesPerElement=\"4\">"
        );
        item(
            o,
            &format!("{w} 4"),
            U32,
            &format!("{vw}:/walls/connectivity"),
        );
        let _ = writeln!(o, "        </Topology>");
        let _ = writeln!(o, "        <Geometry GeometryType=\"XYZ\">");
        item(
            o,
            &format!("{} 3", 4 * w),
            F64,
            &format!("{vw}:/walls/corners"),
        );
        let _ = writeln!(o, "        </Geometry>");
        let _ = writeln!(o, "      </Grid>");
    }
    if g.rods > 0 {
        let r = g.rods;
        let _ = writeln!(o, "      <Grid Name=\"rods\" GridType=\"Uniform\">");
        let _ = writeln!(
            o,
            "        <Topology TopologyType=\"Polyline\" NumberOfElements=\"{r}\" NodesPerElement=\"2\">"
        );
        item(
            o,
            &format!("{r} 2"),
            U32,
            &format!("{vw}:/rods/connectivity"),
        );
        let _ = writeln!(o, "        </Topology>");
        let _ = writeln!(o, "        <Geometry GeometryType=\"XYZ\">");
        item(o, &format!("{} 3", 2 * r), F64, &format!("{vw}:/rods/ends"));
        let _ = writeln!(o, "        </Geometry>");
        attribute(
            o,
            "radius",
            "Scalar",
            &format!("{}", 2 * r),
            F64,
            &format!("{vw}:/rods/radius"),
        );
        let _ = writeln!(o, "      </Grid>");
    }
    let _ = writeln!(o, "    </Grid>");
    s
}

fn document(body: &str) -> String {
    format!(
        "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"2.0\">\n  <Domain>\n{body}  </Domain>\n</Xdmf>\n"
    )
}

/// The sidecar of one state.
pub fn state_document(g: &StateGrid) -> String {
    document(&state_grid(g, None))
}

/// A temporal collection over `(time, state)` pairs (sorted by time by the caller).
pub fn temporal_document(name: &str, states: &[(f64, StateGrid)]) -> String {
    let mut body =
        format!("    <Grid Name=\"{name}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    for (t, g) in states {
        for line in state_grid(g, Some(*t)).lines() {
            body.push_str("  ");
            body.push_str(line);
            body.push('\n');
        }
    }
    body.push_str("    </Grid>\n");
    document(&body)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(walls: usize, rods: usize) -> StateGrid {
        StateGrid {
            name: "s".into(),
            state_file: "s.h5".into(),
            view_file: "s.view.h5".into(),
            spheres: 108,
            walls,
            rods,
        }
    }

    #[test]
    fn grids_point_into_both_files_and_skip_absent_boundaries() {
        let d = state_document(&grid(5, 0));
        assert!(d.contains("s.h5:/particles/position"));
        assert!(d.contains("s.view.h5:/particles/backbone_force"));
        assert!(d.contains("NumberOfElements=\"108\""));
        assert!(d.contains("Name=\"walls\""));
        assert!(!d.contains("Name=\"rods\""));
        let t = temporal_document("h", &[(0.0, grid(5, 12)), (1.0, grid(1, 12))]);
        assert_eq!(t.matches("<Time Value=").count(), 2);
        assert_eq!(t.matches("Name=\"rods\"").count(), 2);
        assert!(t.contains("CollectionType=\"Temporal\""));
    }
}
