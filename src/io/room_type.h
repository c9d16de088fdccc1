/* The room type of a scene (room_types.def): what the manifest's "room" key names, else the
 * first room word of its scene_text. The structure stage narrows the materials a surface may
 * take by it (tiles on walls only in kitchens and bathrooms, carpet not there, ...). */
#ifndef T2S_IO_ROOM_TYPE_H
#define T2S_IO_ROOM_TYPE_H

#include <stddef.h>
#include <stdint.h>

/* T2S_ROOM_<ID>: the row's index in room_types.def; T2S_N_ROOM_TYPES rows; T2S_ROOM_UNKNOWN:
 * no room type known (the class rules alone apply). */
enum {
#define T2S_ROOM_TYPE(id, ...) T2S_ROOM_##id,
#include "io/room_types.def"
#undef T2S_ROOM_TYPE
    T2S_N_ROOM_TYPES,
    T2S_ROOM_UNKNOWN = -1
};
/* Room masks: bit 1 << T2S_ROOM_<ID> per room type. */
#define T2S_ROOM_BIT(id) (1u << T2S_ROOM_##id)
#define T2S_ROOMS_ALL ((1u << T2S_N_ROOM_TYPES) - 1u)
_Static_assert(T2S_N_ROOM_TYPES <= 32, "room masks are 32-bit");

/* "bedroom", "living room", ...; NULL for anything else. */
const char *t2s_room_type_name(int room);
/* The room type of a manifest "room" value or a materials.json "rooms" word: its name or one of
 * its words (case-insensitive, surrounding spaces ignored); T2S_ROOM_UNKNOWN for anything else. */
int t2s_room_type_parse(const char *word);
/* The room type named by the first room word of text (whole words, case-insensitive; at one
 * position the longest phrase wins: "dining room" before "dining"); T2S_ROOM_UNKNOWN when none. */
int t2s_room_type_in_text(const char *text);
/* The names joined by sep ("bedroom, living room, ..."), cut to size. */
void t2s_room_type_list(char *buf, size_t size, const char *sep);

#endif
