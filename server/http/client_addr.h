/*
 * client_addr.h - who a request comes from, for fair queuing and the
 * per-client caps: the peer address of the TCP connection, or, when the
 * peer is a trusted proxy (--trusted-proxy CIDR[,CIDR...]), the address
 * that proxy reports.
 *
 * Which header, and why: the last entry of the last X-Forwarded-For
 * header.  Every common proxy (nginx's $proxy_add_x_forwarded_for, HAProxy's
 * option forwardfor, Traefik) appends the address it saw to that list, so
 * the last entry is the one written by our trusted proxy; every earlier
 * entry came from the client and can be forged.  X-Real-IP is used only
 * when there is no X-Forwarded-For (a proxy set up to send just that).  An
 * entry that is not a plain IPv4 or IPv6 address (a port, "unknown", junk)
 * is ignored and the peer address is used, so a misconfigured proxy makes
 * all its clients one client rather than letting clients pick their key.
 * One proxy hop is supported: the proxy must be the peer.
 *
 * IPv4 peers reached through an IPv6 socket (::ffff:a.b.c.d) count as the
 * IPv4 address, so a CIDR and a key mean the same thing on either socket.
 * Pure functions, no state: callable from any thread.
 */
#ifndef MECANUM_CLIENT_ADDR_H
#define MECANUM_CLIENT_ADDR_H

#include <stddef.h>
#include <stdint.h>
#include <sys/socket.h>

#define CLIENT_ADDR_TEXT 46 /* INET6_ADDRSTRLEN */
#define TRUSTED_PROXY_MAX 8

/* A client's identity.  Two requests are from the same client iff their
 * `bytes` are equal (IPv4 stored as ::ffff:a.b.c.d). */
typedef struct client_addr {
    uint8_t bytes[16];
    char text[CLIENT_ADDR_TEXT]; /* "192.0.2.7" or "2001:db8::1" */
    int via_proxy;               /* 1: taken from the proxy's header */
} client_addr;

typedef struct trusted_proxies {
    size_t count;
    struct {
        uint8_t net[16]; /* IPv4 as ::ffff:a.b.c.d, prefix counted on 128 bits */
        unsigned prefix;
    } nets[TRUSTED_PROXY_MAX];
} trusted_proxies;

/* Parses "" (none), "10.0.0.0/8", "2001:db8::/32", "192.0.2.1" (one host),
 * or up to TRUSTED_PROXY_MAX of them separated by commas.  Returns 0 or
 * -EINVAL. */
int trusted_proxies_parse(const char *spec, trusted_proxies *out);

/* 1 if `addr` (16 bytes, IPv4 mapped) lies in one of the networks. */
int trusted_proxies_contain(const trusted_proxies *tp, const uint8_t addr[16]);

/* The peer's address as a key; -EAFNOSUPPORT for anything but IPv4/IPv6. */
int client_addr_from_sockaddr(const struct sockaddr *sa, client_addr *out);

/*
 * The client behind `peer`: if peer is trusted, the last entry of
 * `forwarded_for` (the last X-Forwarded-For header's value, or NULL), else
 * `real_ip` (X-Real-IP, or NULL); in every other case the peer itself.
 */
void client_addr_resolve(const client_addr *peer, const trusted_proxies *tp,
                         const char *forwarded_for, const char *real_ip, client_addr *out);

#endif
