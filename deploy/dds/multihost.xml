<?xml version="1.0" encoding="UTF-8" ?>
<!-- navrl "multihost" profile: learner and actors on different hosts (DESIGN.md §8).
     UDPv4 only (shared memory cannot cross hosts), large socket buffers for MB-sized
     weight fragments, and discovery through a Fast DDS discovery server instead of
     multicast (which container networks and clouds often drop). Start the server with
         fast-discovery-server -i 0 -l 0.0.0.0 -p 11811 -b
     (-b keeps a backup file in its working directory: a restarted server knows the
     running participants again, which would otherwise never register with it anew)
     and point every navrl process at it with dds.discovery=HOST:PORT (or --discovery);
     the locator below is only the default. Socket buffers above net.core.rmem_max /
     wmem_max are clamped by the kernel; raise those sysctls on hosts that receive weights. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>navrl_udp_multihost</transport_id>
      <type>UDPv4</type>
      <sendBufferSize>8388608</sendBufferSize>
      <receiveBufferSize>8388608</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="navrl_multihost" is_default_profile="true">
    <rtps>
      <name>navrl</name>
      <userTransports>
        <transport_id>navrl_udp_multihost</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config>
          <discoveryProtocol>CLIENT</discoveryProtocol>
          <!-- A peer silent for 5 s is gone (Fast DDS' default is 20 s): a killed learner's
               readers stop holding back the actors' experience writers 5 s after it
               died, and a restarted learner gets chunks again that much sooner. -->
          <leaseDuration><sec>5</sec></leaseDuration>
          <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          <discoveryServersList>
            <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
              <metatrafficUnicastLocatorList>
                <locator>
                  <udpv4>
                    <address>127.0.0.1</address>
                    <port>11811</port>
                  </udpv4>
                </locator>
              </metatrafficUnicastLocatorList>
            </RemoteServer>
          </discoveryServersList>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
