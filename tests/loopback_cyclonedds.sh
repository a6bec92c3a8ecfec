# Sourced by the benchmark and soak scripts (tests/bench, tests/soak): a Cyclone DDS
# configuration for this machine only, for tools that read CYCLONEDDS_URI (ddsperf) and as a
# fallback. It pins 127.0.0.1, no multicast, unicast peer 127.0.0.1; the BRIDS nodes generate
# the same loopback configuration from runtime.network (profile LOOPBACK).
export CYCLONEDDS_URI='<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
