/* What materials.def says about each procedural family (its name, surfaces and rooms) and the surface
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
/* The rooms column: per surface (floor, wall, ceiling) a mask of io/room_types.def's rows. */
#define ROOM(id) T2S_ROOM_BIT(id)
#define ANY T2S_ROOMS_ALL
#define ONLY(mask) (mask)
#define ALL_BUT(mask) (T2S_ROOMS_ALL & ~(uint32_t)(mask))
#define ROOMS(floor, wall, ceiling) { (floor), (wall), (ceiling) }
static const uint32_t FAMILY_ROOMS[T2S_MAT_FAMILIES][3] = {
#define T2S_MAT_FAMILY(id, name, surfaces, sampler, what, rough, rough_joint, rough_var, relief_mm, rooms, ...) \
    [T2S_MAT_##id] = rooms,
#include "style/materials/materials.def"
#undef T2S_MAT_FAMILY
};
#undef ROOM
#undef ANY
#undef ONLY
#undef ALL_BUT
#undef ROOMS

const char *t2s_matlib_family_name(uint32_t family)
{
    return family < T2S_MAT_FAMILIES ? FAMILY_NAMES[family] : "user";
}

uint32_t t2s_mat_family_surfaces(uint32_t family)
{
    return family < T2S_MAT_FAMILIES ? FAMILY_SURFACES[family] : T2S_SURF_ALL;
}

uint32_t t2s_mat_family_rooms(uint32_t family, uint32_t surface)
{
    const int k = surface == T2S_SURF_FLOOR ? 0 : surface == T2S_SURF_WALL ? 1 : surface == T2S_SURF_CEILING ? 2 : -1;
    return family < T2S_MAT_FAMILIES && k >= 0 ? FAMILY_ROOMS[family][k] : T2S_ROOMS_ALL;
}

const char *t2s_mat_surface_name(uint32_t surface)
{
    return surface == T2S_SURF_FLOOR ? "floor" : surface == T2S_SURF_WALL ? "wall" : surface == T2S_SURF_CEILING ? "ceiling" : NULL;
}
