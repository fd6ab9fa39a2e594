# Network namespaces as hosts of a LAN on one machine (sourced by tests/integration/netns_test.sh
# and deploy/bench-netns.sh; root). netns_make TAG ROLE...: namespace TAG-sw holds a bridge
# br0; each namespace TAG-ROLE gets a veth lan0 (10.77.0.2, .3, ... /24, in ROLE order) whose
# peer p-ROLE is on the bridge. The addresses exist only inside those namespaces.
# netns_remove TAG ROLE...: kills what runs in them and deletes them.
netns_make() {
  local tag="$1" i=1 r
  shift
  ip netns add "$tag-sw" &&
    ip -n "$tag-sw" link add br0 type bridge &&
    ip -n "$tag-sw" link set br0 up || return 1
  for r in "$@"; do
    i=$((i + 1))
    ip netns add "$tag-$r" &&
      ip link add lan0 netns "$tag-$r" type veth peer name "p-$r" netns "$tag-sw" &&
      ip -n "$tag-sw" link set "p-$r" master br0 up &&
      ip -n "$tag-$r" addr add "10.77.0.$i/24" dev lan0 &&
      ip -n "$tag-$r" link set lan0 up &&
      ip -n "$tag-$r" link set lo up || return 1
  done
}
netns_remove() {
  local tag="$1" r
  shift
  for r in "$@" sw; do ip netns pids "$tag-$r" 2> /dev/null | xargs -r kill -9 2> /dev/null; done
  for r in "$@" sw; do ip netns del "$tag-$r" 2> /dev/null; done
  return 0
}
