// Block layouts shared by planks, parquet, tiles and brick (Material library: see
// src/style/materials/materials.h). p is in layout units (one unit = the block's short side); the result
// gives the block-local coordinates, so every look is computed per block and the layout
// repeats with the tile because block ids are wrapped modulo the tile's block counts.
#define LAYOUT_GRID 0      // aligned rows of ratio x 1 blocks
#define LAYOUT_RUNNING 1   // rows offset by half a block (stretcher bond, subway tiles)
#define LAYOUT_HERRING 2   // axis-aligned herringbone of ratio x 1 blocks, period 2*ratio units
#define LAYOUT_BASKET 3    // basket weave: ratio x ratio squares of ratio strips, alternating

struct mat_block {
    vec2 local;    // x along the block's length, y across, both in [0,1)
    float len;     // block length in units (ratio)
    uint id;       // hash of the block's wrapped position
    bool vertical; // long side along y
};

// tiles_x/tiles_y: blocks (GRID/RUNNING) or periods (HERRING/BASKET, each 2*ratio units) per tile.
mat_block mat_layout(vec2 uv, int mode, int ratio, int tiles_x, int tiles_y, uint s)
{
    mat_block b;
    b.len = float(ratio);
    b.vertical = false;
    if (mode == LAYOUT_GRID || mode == LAYOUT_RUNNING) {
        vec2 p = uv * vec2(float(tiles_x), float(tiles_y));
        float row = floor(p.y);
        int r = int(row);
        float xr = p.x - ((mode == LAYOUT_RUNNING && mat_wrap(r, 2) == 1) ? 0.5 : 0.0);
        float col = floor(xr);
        b.local = vec2(xr - col, p.y - row);
        b.id = mat_hash(uint(mat_wrap(int(col), tiles_x)), uint(mat_wrap(r, tiles_y)), s);
        return b;
    }
    int per = 2 * ratio;
    int tx = per * tiles_x, ty = per * tiles_y;
    vec2 p = uv * vec2(float(tx), float(ty));
    vec2 fl = floor(p);
    ivec2 c = ivec2(fl);
    vec2 f = p - fl;
    if (mode == LAYOUT_HERRING) {
        // staircases of one horizontal block [k,k+r)x[k,k+1) and one vertical [k,k+1)x[k+1,k+1+r)
        int d = mat_wrap(c.x - c.y, per);
        if (d < ratio) {
            b.local = vec2((float(d) + f.x) / b.len, f.y);
            b.id = mat_hash(uint(mat_wrap(c.x - d, tx)), uint(mat_wrap(c.y, ty)), s);
        } else {
            int e = mat_wrap(c.y - c.x - 1, per);
            b.local = vec2((float(e) + f.y) / b.len, f.x);
            b.id = mat_hash(uint(mat_wrap(c.x, tx)), uint(mat_wrap(c.y - e, ty)), s ^ 0x55u);
            b.vertical = true;
        }
        return b;
    }
    // basket weave
    ivec2 cell = ivec2(floor(p / b.len));
    vec2 q = p - vec2(cell) * b.len;
    bool horiz = mat_wrap(cell.x + cell.y, 2) == 0;
    float strip = floor(horiz ? q.y : q.x);
    uint cid = mat_hash(uint(mat_wrap(cell.x, tx)), uint(mat_wrap(cell.y, ty)), s);
    b.id = mat_hash(cid, uint(strip), s);
    b.local = horiz ? vec2(q.x / b.len, q.y - strip) : vec2(q.y / b.len, q.x - strip);
    b.vertical = !horiz;
    return b;
}

// Distance from a block point to the block's nearest edge, in units.
float mat_block_edge(mat_block b)
{
    return min(min(b.local.x, 1.0 - b.local.x) * b.len, min(b.local.y, 1.0 - b.local.y));
}
