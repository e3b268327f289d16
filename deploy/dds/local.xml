<?xml version="1.0" encoding="UTF-8" ?>
<!-- navrl "local" profile: processes on one host (DESIGN.md §8), UDPv4 over loopback
     with 4 MiB socket buffers (the kernel clamps them to net.core.rmem_max/wmem_max).
     No shared memory: after a process is SIGKILLed, Fast DDS 2.9's SHM transport can stop
     delivering to the process that takes over its port (upstream eProsima/Fast-DDS#5469,
     #5053, PR #4728; seen once here as a restarted actor that never got weights), and a
     crashed actor that `navrl train` restarts must rejoin. deploy/dds/shm.xml is the
     shared-memory variant for runs that never kill processes (about 20x the experience
     throughput of `navrl bench dds`, which this system does not need: see README).
     Compiled into navrl (dds.profile=local); use this file with
     FASTRTPS_DEFAULT_PROFILES_FILE or dds.profile=PATH to change it without rebuilding. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>navrl_udp</transport_id>
      <type>UDPv4</type>
      <sendBufferSize>4194304</sendBufferSize>
      <receiveBufferSize>4194304</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="navrl_local" is_default_profile="true">
    <rtps>
      <name>navrl</name>
      <userTransports>
        <transport_id>navrl_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
