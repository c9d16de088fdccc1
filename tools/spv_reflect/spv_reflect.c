/* Build-time tool: what one compiled compute shader says about its interface, so that the op
 * table (src/gpu/op_table.def) states only what SPIR-V cannot.
 *
 *   spv_reflect MODULE.spv MODULE OUT_ARRAY.h OUT_FACTS.h
 *
 * OUT_ARRAY.h: the module embedded as `const uint32_t t2s_spv_MODULE[]`.
 * OUT_FACTS.h: enum constants t2s_spv_MODULE_{bindings, write_mask, texel_mask, image_mask, push_bytes}:
 *   bindings    descriptors at set 0, bindings 0..n-1 (the highest declared binding + 1)
 *   write_mask  bit i: some OpStore / OpAtomic* / OpCopyMemory (or a pointer operand of an
 *               extended instruction: modf, frexp) reaches binding i through access chains. This decides where gpu_seq puts barriers, so it is decided from the
 *               instructions, not from declarations: a binding without `readonly` that the code
 *               never writes is read-only here.
 *   texel_mask  bit i: binding i is read through a texel buffer view: a uniform texel buffer
 *               (samplerBuffer / textureBuffer) or a read-only storage texel buffer (imageBuffer)
 *   image_mask  bit i: binding i is a storage texel buffer (`readonly imageBuffer`; a subset of
 *               texel_mask). llvmpipe emits imageLoad inline, texelFetch as an out-of-line call.
 *   push_bytes  size of the push-constant block
 * The tool fails (and with it the build) when the shader leaves the contract the runtime assumes:
 * a resource other than storage buffers, uniform texel buffers and read-only storage texel buffers
 * (an imageBuffer without `readonly`: its writes are not traced), a set other than 0, two
 * resources at one binding, a push-constant member that is not a 32-bit scalar (C structs and
 * std430 agree only on those), a store whose target it cannot trace to a variable, or a store
 * into a binding decorated NonWritable. Reflection: SPIRV-Cross's C API; the store walk uses
 * SPIRV-Cross's copy of the Khronos spirv.h for the opcodes. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <spirv_cross/spirv_cross_c.h>

#define MAX_BINDINGS 16

static const char *g_module;

static int fail(const char *msg, const char *detail)
{
    fprintf(stderr, "spv_reflect: %s: %s%s%s\n", g_module, msg, detail ? ": " : "", detail ? detail : "");
    return 1;
}

static int read_words(const char *path, uint32_t **words, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return fail("cannot open", path);
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    if (size < 20 || size % 4) {
        fclose(f);
        return fail("not a SPIR-V module (size)", path);
    }
    *words = malloc((size_t)size);
    if (!*words) {
        fclose(f);
        return fail("out of memory", NULL);
    }
    size_t got = fread(*words, 1, (size_t)size, f);
    fclose(f);
    *n = (size_t)size / 4;
    if (got != (size_t)size || (*words)[0] != SpvMagicNumber) return fail("not a SPIR-V module (magic)", path);
    return 0;
}

/* Pointer operand that an instruction writes through, or 0 when it writes no memory. */
static uint32_t written_pointer(const uint32_t *ins, uint32_t len)
{
    switch ((SpvOp)(ins[0] & 0xffff)) {
    case SpvOpStore:
    case SpvOpAtomicStore:
    case SpvOpCopyMemory:
    case SpvOpCopyMemorySized:
        return len > 1 ? ins[1] : 0;
    case SpvOpAtomicExchange:
    case SpvOpAtomicCompareExchange:
    case SpvOpAtomicCompareExchangeWeak:
    case SpvOpAtomicIIncrement:
    case SpvOpAtomicIDecrement:
    case SpvOpAtomicIAdd:
    case SpvOpAtomicISub:
    case SpvOpAtomicSMin:
    case SpvOpAtomicUMin:
    case SpvOpAtomicSMax:
    case SpvOpAtomicUMax:
    case SpvOpAtomicAnd:
    case SpvOpAtomicOr:
    case SpvOpAtomicXor:
    case SpvOpAtomicFlagTestAndSet:
    case SpvOpAtomicFlagClear:
    case SpvOpAtomicFAddEXT:
    case SpvOpAtomicFMinEXT:
    case SpvOpAtomicFMaxEXT:
        /* result type, result id, pointer (OpAtomicFlagClear: pointer first) */
        if ((ins[0] & 0xffff) == SpvOpAtomicFlagClear) return len > 1 ? ins[1] : 0;
        return len > 3 ? ins[3] : 0;
    default:
        return 0;
    }
}

/* For every id: the id it is derived from when it is a pointer made by an access chain or a
 * copy (0 otherwise); which ids are variables; then each written pointer traced to its variable. */
static int find_written_variables(const uint32_t *w, size_t n, uint8_t **written_out, uint32_t *bound_out)
{
    uint32_t bound = w[3];
    uint32_t *base = calloc(bound, sizeof *base);
    /* the result type of ids that can be pointers without being variables or chains, and the
     * storage class of every pointer type */
    uint32_t *type_of = calloc(bound, sizeof *type_of), *pointer_class = calloc(bound, sizeof *pointer_class);
    uint8_t *is_var = calloc(bound, 1), *written = calloc(bound, 1);
    uint32_t *stores = malloc(n * sizeof *stores), *ext_operands = malloc(n * sizeof *ext_operands);
    size_t n_stores = 0, n_ext = 0;
    int rc = !base || !type_of || !pointer_class || !is_var || !written || !stores || !ext_operands
                 ? fail("out of memory", NULL)
                 : 0;
    for (size_t i = 5; i < n && !rc;) {
        uint32_t len = w[i] >> 16;
        SpvOp op = (SpvOp)(w[i] & 0xffff);
        if (len == 0 || i + len > n) {
            rc = fail("malformed instruction stream", NULL);
            break;
        }
        const uint32_t *ins = w + i;
        switch (op) {
        case SpvOpVariable:
            if (ins[2] < bound) is_var[ins[2]] = 1;
            break;
        case SpvOpAccessChain:
        case SpvOpInBoundsAccessChain:
        case SpvOpPtrAccessChain:
        case SpvOpInBoundsPtrAccessChain:
        case SpvOpCopyObject:
            if (len > 3 && ins[2] < bound) base[ins[2]] = ins[3];
            break;
        case SpvOpTypePointer:
            if (len > 2 && ins[1] < bound) pointer_class[ins[1]] = ins[2] + 1;
            break;
        case SpvOpFunctionParameter:
        case SpvOpPhi:
        case SpvOpSelect:
        case SpvOpLoad:
        case SpvOpFunctionCall:
        case SpvOpUndef:
        case SpvOpConstantNull:
            if (len > 2 && ins[2] < bound) type_of[ins[2]] = ins[1];
            break;
        default:
            break;
        }
        uint32_t p = written_pointer(ins, len);
        if (p) stores[n_stores++] = p;
        if (op == SpvOpExtInst) /* pointer operands (GLSL.std.450 Modf, Frexp) are written */
            for (uint32_t k = 5; k < len && n_ext < n; k++) ext_operands[n_ext++] = ins[k];
        i += len;
    }
    /* an extended instruction's operand that is (derived from) a variable is a pointer it may
     * write; the other operands are values */
    for (size_t e = 0; e < n_ext && !rc; e++) {
        uint32_t id = ext_operands[e];
        for (uint32_t hops = 0; id < bound && !is_var[id] && base[id] && hops < bound; hops++) id = base[id];
        if (id < bound && is_var[id]) written[id] = 1;
    }
    for (size_t s = 0; s < n_stores && !rc; s++) {
        uint32_t id = stores[s];
        for (uint32_t hops = 0; id < bound && !is_var[id] && base[id] && hops < bound; hops++) id = base[id];
        if (id < bound && is_var[id]) {
            written[id] = 1;
            continue;
        }
        /* a pointer parameter (glslang passes `out` arguments so) or a pointer chosen by OpPhi /
         * OpSelect: harmless when its storage class cannot hold a bound buffer; otherwise which
         * binding it reaches is unknown here, and no mask could be trusted */
        uint32_t cls = id < bound && type_of[id] < bound ? pointer_class[type_of[id]] : 0;
        if (cls && cls - 1 != SpvStorageClassStorageBuffer && cls - 1 != SpvStorageClassUniform &&
            cls - 1 != SpvStorageClassPhysicalStorageBuffer && cls - 1 != SpvStorageClassUniformConstant)
            continue;
        char what[32];
        snprintf(what, sizeof what, "id %u", stores[s]);
        rc = fail("a store whose target cannot be traced to a bound variable", what);
    }
    free(base), free(type_of), free(pointer_class), free(is_var), free(stores), free(ext_operands);
    *written_out = written;
    *bound_out = bound;
    return rc;
}

typedef struct facts {
    uint32_t bindings, write_mask, texel_mask, image_mask, push_bytes;
} facts;

static int check_push_members(spvc_compiler c, spvc_type t)
{
    unsigned n = spvc_type_get_num_member_types(t);
    for (unsigned m = 0; m < n; m++) {
        spvc_type mt = spvc_compiler_get_type_handle(c, spvc_type_get_member_type(t, m));
        spvc_basetype bt = spvc_type_get_basetype(mt);
        int scalar = (bt == SPVC_BASETYPE_INT32 || bt == SPVC_BASETYPE_UINT32 || bt == SPVC_BASETYPE_FP32) &&
                     spvc_type_get_vector_size(mt) == 1 && spvc_type_get_columns(mt) == 1 &&
                     spvc_type_get_num_array_dimensions(mt) == 0;
        if (!scalar) return fail("push-constant member is not a 32-bit scalar (C and std430 would disagree)",
                                 spvc_compiler_get_member_name(c, spvc_type_get_base_type_id(t), m));
    }
    return 0;
}

static int reflect(const uint32_t *words, size_t n, facts *out)
{
    memset(out, 0, sizeof *out);
    uint8_t *written = NULL;
    uint32_t bound = 0;
    if (find_written_variables(words, n, &written, &bound)) {
        free(written);
        return 1;
    }
    spvc_context ctx = NULL;
    spvc_parsed_ir ir = NULL;
    spvc_compiler c = NULL;
    spvc_resources res = NULL;
    int rc = 0;
    if (spvc_context_create(&ctx) != SPVC_SUCCESS) {
        free(written);
        return fail("cannot create a SPIRV-Cross context", NULL);
    }
    if (spvc_context_parse_spirv(ctx, words, n, &ir) != SPVC_SUCCESS ||
        spvc_context_create_compiler(ctx, SPVC_BACKEND_NONE, ir, SPVC_CAPTURE_MODE_TAKE_OWNERSHIP, &c) != SPVC_SUCCESS ||
        spvc_compiler_create_shader_resources(c, &res) != SPVC_SUCCESS) {
        rc = fail("SPIRV-Cross cannot parse it", spvc_context_get_last_error_string(ctx));
        goto done;
    }
    static const struct {
        spvc_resource_type type;
        const char *what;
    } forbidden[] = {{SPVC_RESOURCE_TYPE_UNIFORM_BUFFER, "a uniform buffer"},
                     {SPVC_RESOURCE_TYPE_SUBPASS_INPUT, "a subpass input"},
                     {SPVC_RESOURCE_TYPE_ATOMIC_COUNTER, "an atomic counter"},
                     {SPVC_RESOURCE_TYPE_SEPARATE_SAMPLERS, "a sampler"},
                     {SPVC_RESOURCE_TYPE_ACCELERATION_STRUCTURE, "an acceleration structure"},
                     {SPVC_RESOURCE_TYPE_SHADER_RECORD_BUFFER, "a shader record buffer"}};
    for (size_t k = 0; k < sizeof forbidden / sizeof forbidden[0] && !rc; k++) {
        const spvc_reflected_resource *list;
        size_t count;
        spvc_resources_get_resource_list_for_type(res, forbidden[k].type, &list, &count);
        if (count) rc = fail("the runtime binds only storage buffers and texel buffers; it declares",
                             forbidden[k].what);
    }
    static const spvc_resource_type bound_types[] = {SPVC_RESOURCE_TYPE_STORAGE_BUFFER, SPVC_RESOURCE_TYPE_SAMPLED_IMAGE,
                                                     SPVC_RESOURCE_TYPE_SEPARATE_IMAGE, SPVC_RESOURCE_TYPE_STORAGE_IMAGE};
    uint32_t seen = 0;
    for (size_t k = 0; k < 4 && !rc; k++) {
        const spvc_reflected_resource *list;
        size_t count;
        spvc_resources_get_resource_list_for_type(res, bound_types[k], &list, &count);
        for (size_t r = 0; r < count && !rc; r++) {
            const spvc_reflected_resource *v = &list[r];
            unsigned set = spvc_compiler_get_decoration(c, v->id, SpvDecorationDescriptorSet);
            unsigned b = spvc_compiler_get_decoration(c, v->id, SpvDecorationBinding);
            if (set != 0) rc = fail("a resource outside descriptor set 0", v->name);
            else if (b >= MAX_BINDINGS) rc = fail("binding number of 16 or more", v->name);
            else if ((seen >> b) & 1) rc = fail("two resources at one binding", v->name);
            if (rc) break;
            seen |= 1u << b;
            if (b + 1 > out->bindings) out->bindings = b + 1;
            if (bound_types[k] == SPVC_RESOURCE_TYPE_STORAGE_BUFFER) {
                const SpvDecoration *dec;
                size_t nd;
                int non_writable = 0;
                if (spvc_compiler_get_buffer_block_decorations(c, v->id, &dec, &nd) == SPVC_SUCCESS)
                    for (size_t d = 0; d < nd; d++) non_writable |= dec[d] == SpvDecorationNonWritable;
                if (v->id < bound && written[v->id]) {
                    if (non_writable) rc = fail("a store into a binding decorated NonWritable (readonly)", v->name);
                    out->write_mask |= 1u << b;
                }
            } else {
                spvc_type t = spvc_compiler_get_type_handle(c, v->type_id);
                if (spvc_type_get_image_dimension(t) != SpvDimBuffer)
                    rc = fail("an image that is not a texel buffer", v->name);
                if (bound_types[k] == SPVC_RESOURCE_TYPE_STORAGE_IMAGE) {
                    /* imageStore is not traced by the store walk: only read-only storage texel buffers */
                    if (!spvc_compiler_has_decoration(c, v->id, SpvDecorationNonWritable))
                        rc = fail("a storage texel buffer without `readonly` (imageStore is not supported)", v->name);
                    out->image_mask |= 1u << b;
                }
                out->texel_mask |= 1u << b;
            }
        }
    }
    if (!rc && seen != (out->bindings ? (uint32_t)((1ull << out->bindings) - 1) : 0u))
        rc = fail("bindings are not 0..n-1 without gaps", NULL);
    if (!rc) {
        const spvc_reflected_resource *list;
        size_t count;
        spvc_resources_get_resource_list_for_type(res, SPVC_RESOURCE_TYPE_PUSH_CONSTANT, &list, &count);
        if (count > 1) rc = fail("more than one push-constant block", NULL);
        if (count == 1) {
            spvc_type t = spvc_compiler_get_type_handle(c, list[0].base_type_id);
            size_t size = 0;
            rc = check_push_members(c, t);
            if (!rc && spvc_compiler_get_declared_struct_size(c, t, &size) != SPVC_SUCCESS)
                rc = fail("cannot size the push-constant block", spvc_context_get_last_error_string(ctx));
            out->push_bytes = (uint32_t)size;
        }
    }
done:
    spvc_context_destroy(ctx);
    free(written);
    return rc;
}

static int write_array(const char *path, const char *module, const uint32_t *w, size_t n)
{
    FILE *f = fopen(path, "w");
    if (!f) return fail("cannot write", path);
    fprintf(f, "/* Generated by tools/spv_reflect: the SPIR-V of module %s. */\n", module);
    fprintf(f, "const uint32_t t2s_spv_%s[] = {", module);
    for (size_t i = 0; i < n; i++) fprintf(f, "%s0x%08x,", i % 8 ? " " : "\n    ", w[i]);
    fprintf(f, "\n};\n");
    return fclose(f) ? fail("cannot write", path) : 0;
}

static int write_facts(const char *path, const char *module, const facts *x)
{
    FILE *f = fopen(path, "w");
    if (!f) return fail("cannot write", path);
    fprintf(f, "/* Generated by tools/spv_reflect from the SPIR-V of module %s. */\n", module);
    fprintf(f, "enum {\n    t2s_spv_%s_bindings = %u,\n    t2s_spv_%s_write_mask = 0x%x,\n", module, x->bindings, module,
            x->write_mask);
    fprintf(f, "    t2s_spv_%s_texel_mask = 0x%x,\n    t2s_spv_%s_image_mask = 0x%x,\n", module, x->texel_mask, module,
            x->image_mask);
    fprintf(f, "    t2s_spv_%s_push_bytes = %u\n};\n", module, x->push_bytes);
    return fclose(f) ? fail("cannot write", path) : 0;
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: spv_reflect MODULE.spv MODULE OUT_ARRAY.h OUT_FACTS.h\n");
        return 2;
    }
    g_module = argv[2];
    uint32_t *words = NULL;
    size_t n = 0;
    facts x;
    int rc = read_words(argv[1], &words, &n) || reflect(words, n, &x) || write_array(argv[3], argv[2], words, n) ||
             write_facts(argv[4], argv[2], &x);
    free(words);
    if (rc) {
        remove(argv[3]);
        remove(argv[4]);
    }
    return rc;
}
