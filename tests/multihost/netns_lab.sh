#!/bin/bash
# A small "data centre" on one machine for multi-host tests: one network namespace per
# host, each with a veth link to a bridge in the root namespace (no address there, so
# nothing leaves the bridge).
#
#   netns_lab.sh up TAG HOST=ADDR...   create the bridge and one namespace per host
#   netns_lab.sh link TAG HOST up|down take a host's link down or up (the cable)
#   netns_lab.sh down TAG              remove the namespaces, links and bridge
#   netns_lab.sh check                 exit 0 if namespaces can be made here (root, iproute2)
#
# TAG (1-6 of [a-z0-9]) keeps concurrent labs apart; names are <TAG>-<host> for namespaces
# and nv<TAG><host-initial><n> for interfaces (15-character limit).
set -euo pipefail

ns_name() { echo "nv$1-$2"; }
veth_name() { echo "nv$1$3"; }  # root side; $3 = host index

cmd=${1:-}
case "$cmd" in
  check)
    [ "$(id -u)" = 0 ] || { echo "netns lab: needs root (ip netns)"; exit 1; }
    command -v ip >/dev/null || { echo "netns lab: iproute2 'ip' not found"; exit 1; }
    probe="nvprobe$$"
    ip netns add "$probe" 2>/dev/null || { echo "netns lab: 'ip netns add' refused here"; exit 1; }
    ip link add "${probe:0:10}a" type veth peer name "${probe:0:10}b" 2>/dev/null ||
      { ip netns del "$probe"; echo "netns lab: veth pairs refused here"; exit 1; }
    ip link del "${probe:0:10}a"
    ip netns del "$probe"
    ;;
  up)
    tag=$2; shift 2
    bridge="nv${tag}br"
    ip link add "$bridge" type bridge
    ip link set "$bridge" up
    i=0
    for spec in "$@"; do
      host=${spec%%=*}; addr=${spec#*=}
      ns=$(ns_name "$tag" "$host"); veth=$(veth_name "$tag" "$host" "$i")
      ip netns add "$ns"
      ip link add "$veth" type veth peer name eth0 netns "$ns"
      ip link set "$veth" master "$bridge" up
      ip -n "$ns" link set lo up
      ip -n "$ns" addr add "$addr/24" dev eth0
      ip -n "$ns" link set eth0 up
      echo "$host $ns $veth $addr" >> "/tmp/nv${tag}.hosts"
      i=$((i + 1))
    done
    ;;
  link)
    tag=$2; host=$3; state=$4
    veth=$(awk -v h="$host" '$1 == h {print $3}' "/tmp/nv${tag}.hosts")
    [ -n "$veth" ] || { echo "netns lab $tag: no host '$host'"; exit 1; }
    ip link set "$veth" "$state"
    ;;
  down)
    tag=$2
    if [ -f "/tmp/nv${tag}.hosts" ]; then
      while read -r host ns veth addr; do
        ip netns pids "$ns" 2>/dev/null | xargs -r kill -9 2>/dev/null || true
        ip netns del "$ns" 2>/dev/null || true
        ip link del "$veth" 2>/dev/null || true
      done < "/tmp/nv${tag}.hosts"
      rm -f "/tmp/nv${tag}.hosts"
    fi
    ip link del "nv${tag}br" 2>/dev/null || true
    ;;
  *)
    sed -n '2,13p' "$0"; exit 2 ;;
esac
