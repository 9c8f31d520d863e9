//! Input decks for other codes, written from the checked scene (plain text, no I/O here: the
//! CLI writes the folder). [`lammps::decks`] writes one stock-LAMMPS deck per sweep point of
//! a `pair` or `percolation` scene, or refuses the scene with diagnostics that say what LAMMPS cannot express
//! and what would be valid (docs/lammps.md).

pub mod lammps;
