<ServerManagerConfiguration>
  <ProxyGroup name="writers">
    <WriterProxy name="RBFParallelOctreeWriter" class="vtkRBFParallelOctreeWriter"
                 label="RBF Parallel Octree Writer" supports_parallel="1">
      <Documentation short_help="Write an RBF octree in pieces (.prbf index + .rbf pieces).">
        Writes the output of RBF Octree Fit piece by piece: every rank writes the pieces it
        fits as .rbf files next to the index, and rank 0 writes the index (.prbf) once all
        pieces are written. With Number Of Streaming Pieces K > 1 every rank fits and writes
        K pieces one after the other, so its memory holds one piece at a time. Every file is
        written to a temporary name and renamed.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <DataTypeDomain name="input_type">
          <DataType value="vtkHyperTreeGrid" />
        </DataTypeDomain>
      </InputProperty>
      <StringVectorProperty name="FileName" command="SetFileName" number_of_elements="1">
        <Documentation>The index file to write (.prbf).</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="NumberOfStreamingPieces" command="SetNumberOfStreamingPieces"
                         default_values="1" number_of_elements="1">
        <IntRangeDomain name="range" min="1" max="65536" />
        <Documentation>
          Pieces each rank fits and writes one after the other (default 1). Peak memory is
          then about 1/K of the rank's share of the volume plus its octree.
        </Documentation>
      </IntVectorProperty>
      <Hints>
        <Property name="Input" show="0" />
        <Property name="FileName" show="0" />
        <WriterFactory extensions="prbf" file_description="RBF Parallel Octree Files" />
      </Hints>
    </WriterProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
