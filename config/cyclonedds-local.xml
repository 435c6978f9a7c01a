<?xml version="1.0" encoding="UTF-8" ?>
<!-- Loopback-only Cyclone DDS configuration for every participant of the press cell, its tests and
     demos. Unicast discovery with localhost peers; no multicast, no shared memory (iceoryx hangs
     without RouDi). The domain id comes from the program (press-cell picks a fresh one per run). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>48</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="localhost"/>
      </Peers>
    </Discovery>
    <Internal>
      <MultipleReceiveThreads>false</MultipleReceiveThreads>
      <!-- Up to 4 MiB (what the kernel allows; at least its default): a lockstep cell produces
           PlantTruth and PressState at 20 kHz and more, and an observer (a test, a recorder)
           that the machine stalls for a while must not lose them in the socket. -->
      <SocketReceiveBufferSize min="default" max="4MiB"/>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
