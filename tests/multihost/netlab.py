"""A throw-away network of "hosts" on one machine: one network namespace per host, each with
an eth0 veth whose peer sits on a bridge inside a separate bridge namespace. Nothing is
created in the root namespace; everything is removed again by close() (also on failure)."""
import os
import shutil
import signal
import subprocess

SKIP = 77  # ctest SKIP_RETURN_CODE of the multi-host and security suites


class Unavailable(Exception):
    """A prerequisite of a check is missing here: the test exits SKIP, never passes."""


def run(*argv, check=True, stdin=None):
    """Runs argv (text `stdin` as its input); returns its stdout (raises RuntimeError with
    stderr when it fails and check)."""
    p = subprocess.run(argv, input=stdin, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=30)
    if check and p.returncode != 0:
        raise RuntimeError("%s failed (%d): %s" % (" ".join(argv), p.returncode, p.stderr.strip()))
    return p.stdout


def unavailable():
    """Why namespaced networks cannot be built here, or None when they can."""
    if os.geteuid() != 0:
        return "needs root (network namespaces and veth links)"
    if not shutil.which("ip"):
        return "no ip(8) (iproute2)"
    probe = "chorus-probe-%d" % os.getpid()
    p = subprocess.run(["ip", "netns", "add", probe], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        return "ip netns unavailable: " + p.stderr.strip()
    subprocess.run(["ip", "netns", "del", probe])
    return None


class Lab:
    """Hosts on one /24 behind a bridge. Host names are short role names; namespaces get a
    per-run prefix so parallel runs never collide."""

    def __init__(self, subnet="10.231.0", multicast=False):
        self.prefix = "chorus-%d" % os.getpid()
        self.subnet = subnet
        self.multicast = multicast
        self.hosts = {}  # name -> (namespace, address)
        self.ports = {}  # name -> its veth peer on the bridge
        self.bridge_ns = self.prefix + "-br"
        self.namespaces = []
        self._add_ns(self.bridge_ns)
        run("ip", "-n", self.bridge_ns, "link", "add", "br0", "type", "bridge")
        run("ip", "-n", self.bridge_ns, "link", "set", "br0", "up")

    def _add_ns(self, ns):
        run("ip", "netns", "add", ns)
        self.namespaces.append(ns)
        run("ip", "-n", ns, "link", "set", "lo", "up")

    def add_host(self, name):
        """Creates host `name` (namespace + eth0 on the bridge); returns its IPv4 address."""
        ns = "%s-%s" % (self.prefix, name)
        address = "%s.%d" % (self.subnet, len(self.hosts) + 1)
        self._add_ns(ns)
        port = "p%d" % (len(self.hosts) + 1)
        run("ip", "-n", self.bridge_ns, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", ns)
        run("ip", "-n", self.bridge_ns, "link", "set", port, "master", "br0", "up")
        run("ip", "-n", ns, "addr", "add", address + "/24", "dev", "eth0")
        run("ip", "-n", ns, "link", "set", "eth0", "up")
        if not self.multicast:
            # No multicast on the wire: the flag off, and anything sent to 224/4 dropped; UDP to
            # 224/4 (RTPS, not the kernel's IGMP reports) counted.
            run("ip", "-n", ns, "link", "set", "eth0", "multicast", "off")
            if shutil.which("nft"):
                rules = ("table inet chorus {\n chain out {\n  type filter hook output priority 0;\n"
                         "  oifname \"eth0\" ip daddr 224.0.0.0/4 meta l4proto udp counter drop\n"
                         "  oifname \"eth0\" ip daddr 224.0.0.0/4 drop\n }\n}\n")
                run("ip", "netns", "exec", ns, "nft", "-f", "-", stdin=rules)
        self.hosts[name] = (ns, address)
        self.ports[name] = port
        return address

    def ns(self, name):
        """Namespace of host `name`."""
        return self.hosts[name][0]

    def address(self, name):
        """IPv4 address of host `name`."""
        return self.hosts[name][1]

    def wrap(self, name, argv, env=None):
        """argv run inside host `name` (with extra environment variables `env`)."""
        prefix = ["ip", "netns", "exec", self.ns(name)]
        if env:
            prefix += ["env"] + ["%s=%s" % kv for kv in sorted(env.items())]
        return prefix + [str(a) for a in argv]

    def bridge_port(self, name):
        """(bridge namespace, interface): where host `name`'s link meets the bridge."""
        return self.bridge_ns, self.ports[name]

    def counters(self, name):
        """eth0 byte and packet counters of host `name` (from /sys/class/net inside it)."""
        out = run("ip", "netns", "exec", self.ns(name), "sh", "-c",
                  "cd /sys/class/net/eth0/statistics && echo $(cat rx_bytes tx_bytes rx_packets tx_packets)")
        rx, tx, rxp, txp = (int(v) for v in out.split())
        return {"rx_bytes": rx, "tx_bytes": tx, "rx_packets": rxp, "tx_packets": txp}

    def multicast_drops(self, name):
        """UDP packets to multicast addresses that host `name` tried to send (dropped by the
        lab's nft rule); raises Unavailable without nft, RuntimeError without the rule."""
        if self.multicast:
            raise RuntimeError("multicast is on in this lab: nothing is dropped")
        if not shutil.which("nft"):
            raise Unavailable("no nft (nftables): the multicast packets a host sends cannot be counted")
        out = run("ip", "netns", "exec", self.ns(name), "nft", "list", "table", "inet", "chorus")
        words = out.split()
        for word_index, word in enumerate(words):
            if word == "packets":
                return int(words[word_index + 1])
        raise RuntimeError("no packet counter in the nft table of host %s:\n%s" % (name, out))

    def close(self):
        """Kills what still runs inside this lab's namespaces (e.g. children of a killed
        wrapper), then deletes every namespace (and so every veth and the bridge)."""
        for ns in reversed(self.namespaces):
            for pid in run("ip", "netns", "pids", ns, check=False).split():
                try:
                    os.kill(int(pid), signal.SIGKILL)
                except (ProcessLookupError, ValueError):
                    pass
            subprocess.run(["ip", "netns", "del", ns], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.namespaces = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
