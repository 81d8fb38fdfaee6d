//! The HSSV rate-loop design (lpv-synthesis 4.1-4.2, 3.3).
