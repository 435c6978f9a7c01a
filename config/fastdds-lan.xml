<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS 2.9 talking to a press on another machine of the LAN. The press's Cyclone DDS then
     runs with a configuration bound to its LAN interface (config/cyclonedds-local.xml with
     NetworkInterface name="eth0" instead of "lo", Peers naming this client's host, or multicast
     allowed). Here: UDPv4 on the LAN interface only (replace 192.0.2.20, this client's address),
     no shared memory, and the press's address as initial peer (replace 192.0.2.10) over the
     participant indices Cyclone hands out (0..48), so that discovery needs no multicast (Cyclone
     runs with AllowMulticast false in this project). Load it like fastdds-loopback.xml, profile
     "press_participant". The test suite only checks that Fast DDS accepts this file (there is no
     LAN on the CI machine); idl/README.md is the contract. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>press_udp_lan</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>192.0.2.20</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>50</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="press_participant" is_default_profile="true">
      <rtps>
        <name>press-fastdds-client</name>
        <userTransports>
          <transport_id>press_udp_lan</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>192.0.2.10</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
