<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS 2.9 (Debian bookworm libfastrtps-dev) talking to the press cell on this machine, whose
     Cyclone DDS participants use config/cyclonedds-local.xml: bound to `lo`, no multicast,
     unicast discovery towards localhost. Out of the box Fast DDS announces only its non-loopback
     addresses and Cyclone, bound to lo, drops it ("SPDP ... NEW (data meta) (no unicast
     address"). So: one UDPv4 transport restricted to 127.0.0.1, the built-in transports (UDP on
     every interface, shared memory) off, and initial peers at 127.0.0.1 over as many participant
     indices as Cyclone hands out (MaxAutoParticipantIndex 48 there). Load it with
     DomainParticipantFactory::load_XML_profiles_file() and create the participant with the
     profile "press_participant" (or set FASTRTPS_DEFAULT_PROFILES_FILE to this file: it is the
     default profile). Used by tests/fastdds (make test). idl/README.md is the contract. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>press_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Initial peers without a port are tried at the well-known ports of participant
             indices 0 .. maxInitialPeersRange-1: cover Cyclone's 0..48. -->
        <maxInitialPeersRange>50</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="press_participant" is_default_profile="true">
      <rtps>
        <name>press-fastdds-client</name>
        <userTransports>
          <transport_id>press_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
