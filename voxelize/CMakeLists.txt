# Phantoms, meshes -> labels, resampling: plain C on arrays (the label files through vp_io).
vp_module(vp_voxelize vp_core vp_io)
