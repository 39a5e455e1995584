//! pfnav iceoryx2 layer (work in progress).
