//! System tests: they spawn the real `pfnav` binary.
