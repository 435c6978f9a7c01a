<?xml version="1.0" encoding="UTF-8" ?>
<!-- Cyclone DDS configuration for a press line on one LAN (one file for every host: runtime, plant,
     HMI bridge, line PC): multicast discovery on one network interface.
       - A host with one interface besides lo needs nothing: "auto" picks it.
       - A host with several: PRESS_DDS_NETWORK=<network address> picks the interface on that
         network, e.g. PRESS_DDS_NETWORK=10.231.50.0 for 10.231.50.0/24 (the same value on every
         host of that network), or one interface address.
     Ports (UDP, open them on a firewall): multicast 239.255.0.1, discovery 7400 + 250 x domain and
     its unicast ports 7400 + 250 x domain + 10 + 2 x index, data + 11 (index 0..47, one per
     participant on the host). Lease 3 s and SPDP every 1 s: a host that comes back is rediscovered
     within about a second (the 10 s default lease resends SPDP only every 8 s).
     Use it with `--dds-config config/cyclonedds-lan.xml` on every program; add `--security
     DIR/ROLE` for DDS Security (make pki). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <!-- Cyclone 0.10.2 takes "auto" or an address (or network address) here; the newer
           Interfaces/NetworkInterface element has no value that means "auto" when given an
           empty address, so the older element is used (Cyclone logs it as deprecated only at
           config verbosity). -->
      <NetworkInterfaceAddress>${PRESS_DDS_NETWORK:-auto}</NetworkInterfaceAddress>
      <AllowMulticast>true</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>48</MaxAutoParticipantIndex>
      <LeaseDuration>3s</LeaseDuration>
      <SPDPInterval>1s</SPDPInterval>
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
