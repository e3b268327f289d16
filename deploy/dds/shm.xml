<?xml version="1.0" encoding="UTF-8" ?>
<!-- navrl shared-memory profile (use with dds.profile=deploy/dds/shm.xml): processes on
     one host that are never SIGKILLed. A process killed with SIGKILL leaves its SHM port
     behind, and Fast DDS 2.9 can then stop delivering to the process that reuses that
     port (see local.xml); use the default "local" profile when actors may crash.
     Fast DDS 2.9's default shared-memory transport has a 512 KiB segment and crawls on
     MB-sized weights; this one has a 32 MiB segment and 16 MiB messages, so a 6 MB blob
     crosses in one message. UDPv4 stays on for processes in other hosts or namespaces.
     Not compiled in. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>navrl_shm</transport_id>
      <type>SHM</type>
      <segment_size>33554432</segment_size>
      <maxMessageSize>16777216</maxMessageSize>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>navrl_udp</transport_id>
      <type>UDPv4</type>
      <sendBufferSize>4194304</sendBufferSize>
      <receiveBufferSize>4194304</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="navrl_shm" is_default_profile="true">
    <rtps>
      <name>navrl</name>
      <userTransports>
        <transport_id>navrl_shm</transport_id>
        <transport_id>navrl_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
