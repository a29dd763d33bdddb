<ServerManagerConfiguration>
  <ProxyGroup name="writers">
    <WriterProxy name="RBFOctreeWriter" class="vtkRBFOctreeWriter" label="RBF Octree Writer">
      <Documentation short_help="Write an RBF octree (.rbf).">
        Writes the octree of Gaussian RBFs (the output of RBF Octree Fit or of the .rbf
        reader) to a .rbf file: nodes in breadth-first order (compact 12-byte nodes or the
        paper's 32-byte node) with the fit's metadata and checksums. The file is written to a temporary name and renamed, so a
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
      <IntVectorProperty name="NodeEncoding" command="SetNodeEncoding" default_values="0"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry text="As fitted" value="0" />
          <Entry text="32-byte (paper)" value="1" />
          <Entry text="Compact (12 bytes)" value="2" />
        </EnumerationDomain>
        <Documentation>
          Node layout of the file. As fitted: compact where the octree is on the compact
          lattice by construction (RBF Octree Fit's default, a version-2 file), else 32-byte.
          32-byte exports the paper's layout (.rbf version 1). Compact fails for an octree
          that is not on the lattice.
        </Documentation>
      </IntVectorProperty>
      <Hints>
        <Property name="Input" show="0" />
        <Property name="FileName" show="0" />
        <WriterFactory extensions="rbf" file_description="RBF Octree Files" />
      </Hints>
    </WriterProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
