/* What materials.def says about each procedural family (its name and surfaces) and the surface
 * names (Material library: see src/style/materials/materials.h). The bottom of the library:
 * materials.c, materials_user.c and the structure stage look these up; it calls nothing. */
#include "style/materials/materials.h"

static const char *const FAMILY_NAMES[T2S_MAT_FAMILIES] = {
#define T2S_MAT_FAMILY(id, name, ...) [T2S_MAT_##id] = name,
#include "style/materials/materials.def"
#undef T2S_MAT_FAMILY
};
static const uint32_t FAMILY_SURFACES[T2S_MAT_FAMILIES] = {
#define T2S_MAT_FAMILY(id, name, surfaces, ...) [T2S_MAT_##id] = (surfaces),
#include "style/materials/materials.def"
#undef T2S_MAT_FAMILY
};

const char *t2s_matlib_family_name(uint32_t family)
{
    return family < T2S_MAT_FAMILIES ? FAMILY_NAMES[family] : "user";
}

uint32_t t2s_mat_family_surfaces(uint32_t family)
{
    return family < T2S_MAT_FAMILIES ? FAMILY_SURFACES[family] : T2S_SURF_ALL;
}

const char *t2s_mat_surface_name(uint32_t surface)
{
    return surface == T2S_SURF_FLOOR ? "floor" : surface == T2S_SURF_WALL ? "wall" : surface == T2S_SURF_CEILING ? "ceiling" : NULL;
}
