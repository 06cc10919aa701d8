#!/usr/bin/perl
# A replica that dies after the work and before its answer, for
# docker/test.sh: it accepts a request on :8080 and passes it on to a real
# replica (argv[0], host:port).  A POST: it reads that replica's whole
# answer (so a sweep job exists), then closes the client's connection
# without sending a byte, as a replica that crashed there would.  Anything
# else: it relays the answer (so the job polls between the POSTs do not
# mark it down in nginx).  One line per request on stdout: "dropped|relayed
# METHOD PATH (upstream STATUS)".  perl-base only (it is in every image
# built on debian:bookworm-slim).
use strict;
use warnings;
use IO::Socket::INET;

my $upstream = shift or die "usage: test-dropper.pl host:port\n";
$| = 1;
my $server = IO::Socket::INET->new(LocalPort => 8080, Listen => 16, ReuseAddr => 1)
    or die "listen: $!\n";
while (my $client = $server->accept) {
    my $head = '';
    while ($head !~ /\r\n\r\n/) {
        my $n = sysread($client, $head, 4096, length $head);
        last unless $n;
    }
    my ($top, $rest) = split /\r\n\r\n/, $head, 2;
    next unless defined $rest;
    my $length = $top =~ /^content-length:\s*(\d+)/im ? $1 : 0;
    while (length $rest < $length) {
        my $n = sysread($client, $rest, $length - length $rest, length $rest);
        last unless $n;
    }
    $top =~ s/^connection:[^\r]*\r\n//gim;
    my $peer = IO::Socket::INET->new(PeerAddr => $upstream) or die "connect $upstream: $!\n";
    print $peer "$top\r\nConnection: close\r\n\r\n$rest";
    my $answer = '';
    1 while sysread($peer, $answer, 65536, length $answer);
    close $peer;
    my ($line) = $top =~ /^(\S+ \S+)/;
    my ($status) = $answer =~ m{^HTTP/1\.\d (\d+)};
    my $drop = $line =~ /^POST /;
    print $client $answer unless $drop;
    print $drop ? 'dropped' : 'relayed', " $line (upstream ", $status // 'none', ")\n";
    close $client;    # after a POST, no answer: nginx sees the connection closed
}
