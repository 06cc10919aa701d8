/* client_addr.c - see client_addr.h. */
#include "client_addr.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const uint8_t v4_mapped_prefix[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff};

static int is_v4_mapped(const uint8_t a[16])
{
    return memcmp(a, v4_mapped_prefix, sizeof v4_mapped_prefix) == 0;
}

static void set_text(client_addr *c)
{
    const char *ok = is_v4_mapped(c->bytes) ? inet_ntop(AF_INET, c->bytes + 12, c->text, sizeof c->text)
                                           : inet_ntop(AF_INET6, c->bytes, c->text, sizeof c->text);
    if (!ok)
        snprintf(c->text, sizeof c->text, "?");
}

/* A plain IPv4 or IPv6 address of exactly n characters into 16 bytes. */
static int parse_ip(const char *s, size_t n, uint8_t out[16], int *is_v4)
{
    char buf[CLIENT_ADDR_TEXT];
    if (n == 0 || n >= sizeof buf)
        return -EINVAL;
    memcpy(buf, s, n);
    buf[n] = '\0';
    struct in_addr v4;
    if (inet_pton(AF_INET, buf, &v4) == 1) {
        memcpy(out, v4_mapped_prefix, 12);
        memcpy(out + 12, &v4, 4);
        *is_v4 = 1;
        return 0;
    }
    if (inet_pton(AF_INET6, buf, out) == 1) {
        *is_v4 = 0; /* "::ffff:a.b.c.d/104" counts bits on 128 */
        return 0;
    }
    return -EINVAL;
}

static int parse_cidr(const char *s, size_t n, trusted_proxies *tp)
{
    const char *slash = memchr(s, '/', n);
    size_t addr_len = slash ? (size_t)(slash - s) : n;
    int is_v4 = 0;
    uint8_t *net = tp->nets[tp->count].net;
    if (parse_ip(s, addr_len, net, &is_v4) != 0)
        return -EINVAL;
    unsigned bits = is_v4 ? 32 : 128;
    unsigned prefix = bits;
    if (slash) {
        char num[8];
        size_t k = n - addr_len - 1;
        if (k == 0 || k >= sizeof num || strspn(slash + 1, "0123456789") < k)
            return -EINVAL;
        memcpy(num, slash + 1, k);
        num[k] = '\0';
        prefix = (unsigned)strtoul(num, NULL, 10);
        if (prefix > bits)
            return -EINVAL;
    }
    tp->nets[tp->count].prefix = prefix + (128 - bits);
    tp->count++;
    return 0;
}

int trusted_proxies_parse(const char *spec, trusted_proxies *out)
{
    memset(out, 0, sizeof *out);
    for (const char *p = spec; *p;) {
        p += strspn(p, " \t,");
        size_t n = strcspn(p, " \t,");
        if (n == 0)
            break;
        if (out->count == TRUSTED_PROXY_MAX || parse_cidr(p, n, out) != 0) {
            memset(out, 0, sizeof *out);
            return -EINVAL;
        }
        p += n;
    }
    return 0;
}

static int in_net(const uint8_t addr[16], const uint8_t net[16], unsigned prefix)
{
    unsigned whole = prefix / 8, rest = prefix % 8;
    if (memcmp(addr, net, whole) != 0)
        return 0;
    if (rest == 0)
        return 1;
    uint8_t mask = (uint8_t)(0xff << (8 - rest));
    return (addr[whole] & mask) == (net[whole] & mask);
}

int trusted_proxies_contain(const trusted_proxies *tp, const uint8_t addr[16])
{
    for (size_t i = 0; i < tp->count; i++)
        if (in_net(addr, tp->nets[i].net, tp->nets[i].prefix))
            return 1;
    return 0;
}

int client_addr_from_sockaddr(const struct sockaddr *sa, client_addr *out)
{
    memset(out, 0, sizeof *out);
    if (sa && sa->sa_family == AF_INET) {
        const struct sockaddr_in *in = (const struct sockaddr_in *)(const void *)sa;
        memcpy(out->bytes, v4_mapped_prefix, 12);
        memcpy(out->bytes + 12, &in->sin_addr, 4);
    } else if (sa && sa->sa_family == AF_INET6) {
        const struct sockaddr_in6 *in6 = (const struct sockaddr_in6 *)(const void *)sa;
        memcpy(out->bytes, &in6->sin6_addr, 16);
    } else {
        snprintf(out->text, sizeof out->text, "?");
        return -EAFNOSUPPORT;
    }
    set_text(out);
    return 0;
}

/* The last comma-separated entry of a list, trimmed: [*start, *start + *n). */
static void last_entry(const char *list, const char **start, size_t *n)
{
    const char *comma = strrchr(list, ',');
    const char *s = comma ? comma + 1 : list;
    s += strspn(s, " \t");
    size_t len = strlen(s);
    while (len > 0 && (s[len - 1] == ' ' || s[len - 1] == '\t'))
        len--;
    *start = s;
    *n = len;
}

void client_addr_resolve(const client_addr *peer, const trusted_proxies *tp,
                         const char *forwarded_for, const char *real_ip, client_addr *out)
{
    *out = *peer;
    const char *reported = forwarded_for ? forwarded_for : real_ip;
    if (!reported || !trusted_proxies_contain(tp, peer->bytes))
        return;
    const char *s;
    size_t n;
    last_entry(reported, &s, &n);
    client_addr c;
    memset(&c, 0, sizeof c);
    int is_v4;
    if (parse_ip(s, n, c.bytes, &is_v4) != 0)
        return;
    c.via_proxy = 1;
    set_text(&c);
    *out = c;
}
