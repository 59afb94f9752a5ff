#pragma once
// src/core: explicit instantiation for every dimension the library supports (SPEC §0: n = 1..4
// must instantiate; meshes exist for n = 2..4). A file defines a macro M(n) instantiating its
// templates for one n and expands CEDAR_EACH_DIMENSION(M) once.

#define CEDAR_EACH_DIMENSION(M) M(1) M(2) M(3) M(4)
#define CEDAR_EACH_MESH_DIMENSION(M) M(2) M(3) M(4)
