/*
 * test_client_addr.c - the client identity used for fairness and the
 * per-client caps (server/http/client_addr.h): CIDR parsing, membership, and
 * which address a request counts as, with and without a trusted proxy.
 * Expected values are written by hand from the addresses, not computed.
 */
#include <arpa/inet.h>
#include <netinet/in.h>
#include <string.h>

#include "../server/http/client_addr.h"
#include "check.h"

static client_addr peer4(const char *ip)
{
    struct sockaddr_in sa = {.sin_family = AF_INET};
    inet_pton(AF_INET, ip, &sa.sin_addr);
    client_addr c;
    client_addr_from_sockaddr((const struct sockaddr *)&sa, &c);
    return c;
}

static client_addr peer6(const char *ip)
{
    struct sockaddr_in6 sa = {.sin6_family = AF_INET6};
    inet_pton(AF_INET6, ip, &sa.sin6_addr);
    client_addr c;
    client_addr_from_sockaddr((const struct sockaddr *)&sa, &c);
    return c;
}

static void test_parse(void)
{
    trusted_proxies tp;
    CHECK(trusted_proxies_parse("", &tp) == 0 && tp.count == 0);
    CHECK(trusted_proxies_parse("10.0.0.0/8", &tp) == 0 && tp.count == 1 && tp.nets[0].prefix == 96 + 8);
    CHECK(trusted_proxies_parse("192.0.2.1", &tp) == 0 && tp.nets[0].prefix == 128);
    CHECK(trusted_proxies_parse("2001:db8::/32", &tp) == 0 && tp.nets[0].prefix == 32);
    CHECK(trusted_proxies_parse(" 172.16.0.0/12, fd00::/8 ", &tp) == 0 && tp.count == 2);
    CHECK(trusted_proxies_parse("10.0.0.0/33", &tp) != 0 && tp.count == 0);
    CHECK(trusted_proxies_parse("2001:db8::/129", &tp) != 0);
    CHECK(trusted_proxies_parse("10.0.0.0/", &tp) != 0);
    CHECK(trusted_proxies_parse("10.0.0.0/8x", &tp) != 0);
    CHECK(trusted_proxies_parse("10.0.0/8", &tp) != 0);
    CHECK(trusted_proxies_parse("example.org", &tp) != 0);
    CHECK(trusted_proxies_parse("1.1.1.1,2.2.2.2,3.3.3.3,4.4.4.4,5.5.5.5,6.6.6.6,7.7.7.7,8.8.8.8,9.9.9.9", &tp) != 0);
}

static void test_contain(void)
{
    trusted_proxies tp;
    trusted_proxies_parse("172.16.0.0/12,2001:db8:ab00::/40", &tp);
    CHECK(trusted_proxies_contain(&tp, peer4("172.16.0.1").bytes));
    CHECK(trusted_proxies_contain(&tp, peer4("172.31.255.255").bytes)); /* last of /12 */
    CHECK(!trusted_proxies_contain(&tp, peer4("172.32.0.0").bytes));    /* first past it */
    CHECK(!trusted_proxies_contain(&tp, peer4("10.0.0.1").bytes));
    CHECK(trusted_proxies_contain(&tp, peer6("2001:db8:abff::1").bytes));
    CHECK(!trusted_proxies_contain(&tp, peer6("2001:db8:ac00::1").bytes));
    /* an IPv4 peer seen through an IPv6 socket is the same address */
    CHECK(trusted_proxies_contain(&tp, peer6("::ffff:172.20.1.2").bytes));
    CHECK(strcmp(peer6("::ffff:172.20.1.2").text, "172.20.1.2") == 0);
    trusted_proxies none;
    trusted_proxies_parse("", &none);
    CHECK(!trusted_proxies_contain(&none, peer4("127.0.0.1").bytes));
}

static void test_resolve(void)
{
    trusted_proxies tp;
    trusted_proxies_parse("172.16.0.0/12", &tp);
    client_addr proxy = peer4("172.18.0.5"), stranger = peer4("198.51.100.9"), c;

    /* the proxy's own entry is the last one; earlier ones are the client's */
    client_addr_resolve(&proxy, &tp, "203.0.113.66, 192.0.2.44", NULL, &c);
    CHECK(strcmp(c.text, "192.0.2.44") == 0 && c.via_proxy == 1);
    client_addr_resolve(&proxy, &tp, "192.0.2.44", "203.0.113.1", &c);
    CHECK(strcmp(c.text, "192.0.2.44") == 0); /* X-Forwarded-For wins */
    client_addr_resolve(&proxy, &tp, NULL, " 2001:db8::7 ", &c);
    CHECK(strcmp(c.text, "2001:db8::7") == 0 && c.via_proxy);
    /* a peer outside the CIDR names itself, whatever it sends */
    client_addr_resolve(&stranger, &tp, "192.0.2.44", "192.0.2.45", &c);
    CHECK(strcmp(c.text, "198.51.100.9") == 0 && c.via_proxy == 0);
    /* junk, ports, "unknown", empty: the proxy itself, never a forged key */
    const char *junk[] = {"unknown", "192.0.2.44:5000", "", "192.0.2.44, ", "1.2.3.4.5", "[2001:db8::1]"};
    for (size_t i = 0; i < sizeof junk / sizeof junk[0]; i++) {
        client_addr_resolve(&proxy, &tp, junk[i], NULL, &c);
        CHECK(strcmp(c.text, "172.18.0.5") == 0 && c.via_proxy == 0);
    }
    /* same client through either header: same key */
    client_addr a, b;
    client_addr_resolve(&proxy, &tp, "192.0.2.44", NULL, &a);
    client_addr_resolve(&proxy, &tp, NULL, "::ffff:192.0.2.44", &b);
    CHECK(memcmp(a.bytes, b.bytes, 16) == 0);
    struct sockaddr unix_sa = {.sa_family = AF_UNIX};
    CHECK(client_addr_from_sockaddr(&unix_sa, &c) != 0);
    CHECK(client_addr_from_sockaddr(NULL, &c) != 0);
}

int main(void)
{
    test_parse();
    test_contain();
    test_resolve();
    return check_summary("test_client_addr");
}
