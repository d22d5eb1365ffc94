//! Path planning for ORMP (dissertation Ch. 4.2.2): graphs from GO/NO-GO maps (uniform grids
//! and a navigation mesh), Dijkstra and A*, the Physarum solver of Alg. 4.1 (Eqs. 4.18-4.28)
//! for one vehicle, for dynamic maps with a warm start, and for several vehicles (Eqs.
//! 4.29-4.30), an exact assignment baseline (all-pairs Dijkstra and the Hungarian
//! method), and RRT* (Sec. 5.1.3, neighbour radius of Eq. 5.2) on continuous obstacle maps
//! or GO/NO-GO rasters, with a hook for the reliability constraints of Ch. 5 ([`rrt`]).

pub mod assign;
pub mod edgelist;
pub mod error;
pub mod gomap;
pub mod graph;
pub mod grid;
pub mod navmesh;
pub mod physarum;
pub mod plan;
pub mod rrt;
pub mod search;

pub use error::{PlanError, Result};
pub use gomap::GoMap;
pub use graph::{Edge, Graph};
pub use grid::{Connectivity, GridGraph};
pub use navmesh::NavMesh;
pub use rrt::{
    Disc, EdgeConstraint, Neighbours, Obstacles, Polygon, RrtOptions, RrtResult, Unconstrained,
    Workspace, rrt_star,
};
