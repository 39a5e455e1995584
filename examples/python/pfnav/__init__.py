"""pfnav behaviour modules in Python: the frames (`pfnav.frames`, ctypes) and the node protocol
of a module process (`pfnav.node.run_module`), over the iceoryx2 Python package (0.10.0)."""
