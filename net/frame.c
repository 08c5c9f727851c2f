/* Frame header encoding and validation.  The limits are per type so a peer that has not yet
 * authenticated can make the daemon allocate at most FRAME_MAX_AUTH bytes. */
#include "net/frame.h"

#include "net/wire.h"

static const struct { int type; const char *name; uint32_t max; } types[] = {
    { FRAME_HELLO, "HELLO", FRAME_MAX_AUTH },     { FRAME_CHALLENGE, "CHALLENGE", FRAME_MAX_AUTH },
    { FRAME_AUTH, "AUTH", FRAME_MAX_AUTH },       { FRAME_WELCOME, "WELCOME", FRAME_MAX_AUTH },
    { FRAME_REFUSE, "REFUSE", FRAME_MAX_AUTH },   { FRAME_SPAWN, "SPAWN", FRAME_MAX_CTL },
    { FRAME_SPAWNED, "SPAWNED", FRAME_MAX_CTL },  { FRAME_KILL, "KILL", FRAME_MAX_CTL },
    { FRAME_EXIT, "EXIT", FRAME_MAX_CTL },        { FRAME_OUTPUT, "OUTPUT", FRAME_MAX_CTL },
    { FRAME_BYE, "BYE", FRAME_MAX_CTL },          { FRAME_HALT, "HALT", FRAME_MAX_CTL },
    { FRAME_PCHAL, "PCHAL", FRAME_MAX_AUTH },
    { FRAME_PAUTH, "PAUTH", FRAME_MAX_AUTH },     { FRAME_MSG, "MSG", FRAME_MAX_MSG },
    { FRAME_LOOKUP, "LOOKUP", FRAME_MAX_CTL },    { FRAME_ADDR, "ADDR", FRAME_MAX_CTL },
    { FRAME_DEAD, "DEAD", FRAME_MAX_CTL },        { FRAME_NOTIFY, "NOTIFY", FRAME_MAX_CTL },
    { FRAME_GROUP, "GROUP", FRAME_MAX_CTL },      { FRAME_GREPLY, "GREPLY", FRAME_MAX_CTL },
    { FRAME_PACK, "PACK", FRAME_MAX_AUTH },
};

static int find(int type)
{
    for (int i = 0; i < (int)(sizeof types / sizeof types[0]); i++)
        if (types[i].type == type) return i;
    return -1;
}

uint32_t frame_max_len(int type)
{
    int i = find(type);
    return i < 0 ? 0 : types[i].max;
}

const char *frame_type_name(int type)
{
    int i = find(type);
    return i < 0 ? "?" : types[i].name;
}

void frame_make(frame_hdr *h, int type, int32_t tag, uint32_t src, uint32_t dst, uint32_t len)
{
    h->type = (uint8_t)type;
    h->version = FRAME_VERSION;
    h->flags = 0;
    h->tag = tag;
    h->src = src;
    h->dst = dst;
    h->len = len;
}

void frame_encode(const frame_hdr *h, uint8_t out[FRAME_HDR])
{
    wire_be32_store(out, FRAME_MAGIC);
    out[4] = h->version;
    out[5] = h->type;
    wire_be16_store(out + 6, h->flags);
    wire_be32_store(out + 8, (uint32_t)h->tag);
    wire_be32_store(out + 12, h->src);
    wire_be32_store(out + 16, h->dst);
    wire_be32_store(out + 20, h->len);
}

int frame_decode(const uint8_t in[FRAME_HDR], frame_hdr *h, mural_error *e)
{
    uint32_t magic = wire_be32_load(in);
    if (magic != FRAME_MAGIC)
        return err_set(e, MURAL_EPROTO, "frame: bad magic 0x%08x, expected 0x%08x",
                       (unsigned)magic, (unsigned)FRAME_MAGIC);
    h->version = in[4];
    if (h->version != FRAME_VERSION)
        return err_set(e, MURAL_EPROTO, "frame: version %u, expected %d", h->version,
                       FRAME_VERSION);
    h->type = in[5];
    h->flags = wire_be16_load(in + 6);
    uint32_t tag = wire_be32_load(in + 8);
    h->tag = tag <= INT32_MAX ? (int32_t)tag : (int32_t)(tag - 0x80000000u) - INT32_MAX - 1;
    h->src = wire_be32_load(in + 12);
    h->dst = wire_be32_load(in + 16);
    h->len = wire_be32_load(in + 20);
    uint32_t max = frame_max_len(h->type);
    if (max == 0) return err_set(e, MURAL_EFORMAT, "frame: unknown type %u", h->type);
    if ((h->flags & ~(FRAME_F_SEALED | FRAME_F_HDRONLY)) ||
        ((h->flags & FRAME_F_HDRONLY) && !(h->flags & FRAME_F_SEALED)))
        return err_set(e, MURAL_EFORMAT, "frame: flags 0x%04x unknown", h->flags);
    if (h->len > max)
        return err_set(e, MURAL_ERANGE, "frame: %s payload of %u bytes exceeds limit %u",
                       frame_type_name(h->type), (unsigned)h->len, (unsigned)max);
    return 0;
}
