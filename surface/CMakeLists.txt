# Surfaces: plain C on arrays (OpenMP through vp_core, cJSON and the mesh formats through vp_io).
vp_module(vp_surface vp_core vp_io)
