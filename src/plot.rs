//! PNG plots of result CSVs.
