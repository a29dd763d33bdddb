<ServerManagerConfiguration>
  <ProxyGroup name="writers">
    <WriterProxy name="RBFOctreeWriter" class="vtkRBFOctreeWriter" label="RBF Octree Writer">
      <Documentation short_help="Write an RBF octree (.rbf).">
        Writes the octree of Gaussian RBFs (the output of RBF Octree Fit or of the .rbf
        reader) to a .rbf file: 32-byte nodes in breadth-first order with the fit's
        metadata and a checksum. The file is written to a temporary name and renamed, so a
        failed write never leaves a truncated file.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <DataTypeDomain name="input_type">
          <DataType value="vtkHyperTreeGrid" />
        </DataTypeDomain>
      </InputProperty>
      <StringVectorProperty name="FileName" command="SetFileName" number_of_elements="1">
        <Documentation>The file to write.</Documentation>
      </StringVectorProperty>
      <Hints>
        <Property name="Input" show="0" />
        <Property name="FileName" show="0" />
        <WriterFactory extensions="rbf" file_description="RBF Octree Files" />
      </Hints>
    </WriterProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
