<?xml version="1.0" encoding="UTF-8" ?>
<!-- Cyclone DDS configuration for a network without multicast: unicast discovery with the peers
     listed in PRESS_DDS_PEERS (comma-separated host names or addresses, e.g.
     PRESS_DDS_PEERS=10.231.50.1,10.231.50.2,10.231.50.3; the host's own address may be in the
     list, so one value fits every host). Without PRESS_DDS_PEERS the participant is not created
     and Cyclone says why. PRESS_DDS_NETWORK selects the interface as in cyclonedds-lan.xml.
     Ports (UDP): each peer is probed on 7400 + 250 x domain + 10 + 2 x index for index 0..8
     (discovery) and + 11 for data; ParticipantIndex auto is required (with the default "none"
     the ports are random and peers find nobody, without an error). Lease 3 s, SPDP every 1 s. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <NetworkInterfaceAddress>${PRESS_DDS_NETWORK:-auto}</NetworkInterfaceAddress>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>48</MaxAutoParticipantIndex>
      <LeaseDuration>3s</LeaseDuration>
      <SPDPInterval>1s</SPDPInterval>
      <Peers>
        <Peer Address="${PRESS_DDS_PEERS:?set PRESS_DDS_PEERS to the peers (comma-separated) for cyclonedds-peers.xml}"/>
      </Peers>
    </Discovery>
    <Internal>
      <MultipleReceiveThreads>false</MultipleReceiveThreads>
      <SocketReceiveBufferSize min="default" max="4MiB"/>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
